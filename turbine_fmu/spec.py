"""NREL 5 MW turbine data (rotor, drivetrain, nacelle geometry, tower) with their sources.

Sources: Jonkman et al. 2009, NREL/TP-500-38060 ("Definition of a 5-MW reference wind turbine")
and its public OpenFAST model (ElastoDyn/AeroDyn files shipped in ROSCO's examples, copied to
``data/nrel5mw``); the paper (hybrid platform) for the RNA (350 t at 87.6 m). The tower is the
OC4 floating tower declared in ``hexsim_common.tower`` (10 -> 87.6 m above SWL, 6.5 -> 3.87 m,
walls 0.027 -> 0.019 m: 249.6 t at 43.35 m), the hydro mass model's too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hexsim_common import tower


@dataclass
class TurbineSpec:
    """Everything the turbine model needs besides the aero tables and the controller tuning."""

    rho_air: float = 1.225  # AeroDyn AirDens
    rotor_radius: float = 63.0  # TipRad
    rotor_mass: float = 110_000.0  # hub 56.78 t + 3 blades (TP-500-38060 Table 1-1)
    rotor_inertia: float = 38_677_040.0  # blades + hub about the shaft [kg m2]
    generator_inertia: float = 534.116  # about the HSS [kg m2]
    gearbox_ratio: float = 97.0
    generator_efficiency: float = 0.944
    rated_power: float = 5.0e6  # electrical [W]
    rated_rotor_speed: float = 12.1 * 2 * math.pi / 60  # [rad/s]
    shaft_tilt: float = math.radians(5.0)
    overhang: float = 5.0191  # yaw axis to rotor apex, upwind [m]
    twr2shft: float = 1.96256  # tower top to shaft [m]
    tower_top: float = tower.TOP_HEIGHT  # above SWL at rest [m]
    tower_base: float = tower.BASE_HEIGHT  # deck (freeboard) above SWL [m]
    tower_mass: float = tower.MASS  # [kg], the tube's
    tower_cog: float = tower.COG  # above SWL [m]
    rna_mass: float = 350_000.0
    rna_cog: float = 87.6  # above SWL [m]
    tower_base_diameter: float = tower.BASE_DIAMETER
    tower_base_thickness: float = tower.BASE_THICKNESS
    tower_top_diameter: float = tower.TOP_DIAMETER
    tower_top_thickness: float = tower.TOP_THICKNESS
    tower_drag_coefficient: float = 1.0  # AeroDyn TwrCd of the NREL 5 MW model

    @property
    def drivetrain_inertia(self) -> float:
        """Rotor plus generator inertia about the low-speed shaft [kg m2] (ROSCO WE_Jtot)."""
        return self.rotor_inertia + self.gearbox_ratio**2 * self.generator_inertia

    @property
    def rated_generator_torque(self) -> float:
        """HSS torque at rated electrical power and rated speed [N m] (43 093.55 N m)."""
        return self.rated_power / (
            self.generator_efficiency * self.rated_rotor_speed * self.gearbox_ratio
        )

    @property
    def hub_body(self) -> tuple[float, float, float]:
        """Rotor apex in the platform frame at rest (x downwind, z up) [m]: (-5.0, 0, 90.0)."""
        return (
            -self.overhang * math.cos(self.shaft_tilt),
            0.0,
            self.tower_top + self.twr2shft + self.overhang * math.sin(self.shaft_tilt),
        )

    @property
    def shaft_axis_body(self) -> tuple[float, float, float]:
        """Unit vector along the shaft, pointing downwind (thrust direction), in the body frame."""
        return (math.cos(self.shaft_tilt), 0.0, -math.sin(self.shaft_tilt))

    def tower_section(self, diameter: float, thickness: float) -> dict[str, float]:
        """Area, second moment, section modulus and polar moment of a circular tube."""
        d_in = diameter - 2 * thickness
        area = math.pi / 4 * (diameter**2 - d_in**2)
        inertia = math.pi / 64 * (diameter**4 - d_in**4)
        return {
            "area": area,
            "inertia": inertia,
            "modulus": inertia / (diameter / 2),
            "polar": 2 * inertia,
        }
