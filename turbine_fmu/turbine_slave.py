"""Turbine FMU: thin pythonfmu wrapper over :class:`turbine_fmu.turbine.Turbine`.

Inputs, outputs and the fixed parameter names follow the interface contract; see the README
paragraph "turbine.fmu" for use on its own.
"""

from __future__ import annotations

import math
from pathlib import Path

from hexsim_common.errors import HexsimInputError, check_finite, check_positive, check_range
from hexsim_common.fmi_slave import HexsimSlave
from turbine_fmu.controller import ControllerParams
from turbine_fmu.discon import DisconController
from turbine_fmu.spec import TurbineSpec
from turbine_fmu.tables import DEFAULT_TABLES, RotorTables
from turbine_fmu.turbine import Turbine, WindSetup
from turbine_fmu.wind import generate_turbulence, parse_steps, read_bts

# every module is imported here, at load time: pythonfmu FMUs of one process share sys.modules,
# and a later instance's import must not depend on the first instance's (maybe deleted) folder
TABLE_RESOURCE = DEFAULT_TABLES.name

_POSE = [
    ("x", "m", "surge of the platform reference point"),
    ("y", "m", "sway"),
    ("z", "m", "heave"),
    ("roll", "rad", "roll"),
    ("pitch", "rad", "pitch"),
    ("yaw", "rad", "yaw"),
    ("vx", "m/s", "velocity x of the reference point"),
    ("vy", "m/s", "velocity y"),
    ("vz", "m/s", "velocity z"),
    ("wx", "rad/s", "angular velocity x (global)"),
    ("wy", "rad/s", "angular velocity y (global)"),
    ("wz", "rad/s", "angular velocity z (global)"),
    ("ax", "m/s2", "acceleration x of the reference point"),
    ("ay", "m/s2", "acceleration y"),
    ("az", "m/s2", "acceleration z"),
    ("alphax", "rad/s2", "angular acceleration x (global)"),
    ("alphay", "rad/s2", "angular acceleration y (global)"),
    ("alphaz", "rad/s2", "angular acceleration z (global)"),
]
_LOADS = [
    ("Fx", "N"),
    ("Fy", "N"),
    ("Fz", "N"),
    ("Mx", "N.m"),
    ("My", "N.m"),
    ("Mz", "N.m"),
]
_OUT = [
    ("rotor_speed", "rad/s", "rotor speed"),
    ("gen_torque", "N.m", "generator torque (high-speed shaft)"),
    ("blade_pitch", "rad", "collective blade pitch"),
    ("power_elec", "W", "electrical power"),
    ("thrust", "N", "aerodynamic rotor thrust along the shaft"),
    ("wind_hub", "m/s", "free wind speed at the hub"),
    ("wind_rotor_effective", "m/s", "rotor-effective wind normal to the rotor, relative to hub"),
    ("tower_base_moment", "N.m", "tower-base bending moment"),
    ("tower_base_stress", "Pa", "tower-base von Mises stress"),
]
_TUNING = [
    ("omega_vs", 0.12, "rad/s", "torque loop natural frequency"),
    ("zeta_vs", 1.5, "", "torque loop damping ratio"),
    ("omega_pc", 0.33, "rad/s", "pitch loop natural frequency"),
    ("zeta_pc", 5.1, "", "pitch loop damping ratio"),
    ("kp_float", 0.31, "s/m", "floating feedback gain on the hub fore-aft velocity [rad/(m/s)]"),
    ("ps_percent", 1.0, "", "peak shaving thrust limit / peak thrust (1 = off)"),
    ("max_pitch_rate", math.radians(8.0), "rad/s", "pitch rate limit"),
]
_TOWER = [
    ("tower_base_diameter", 6.0, "m", "tower outer diameter at the base"),
    ("tower_base_thickness", 0.027, "m", "tower wall thickness at the base"),
    ("tower_top_diameter", 3.87, "m", "tower outer diameter at the top"),
    ("tower_top_thickness", 0.019, "m", "tower wall thickness at the top"),
    ("tower_base_height", 10.0, "m", "tower base (deck) above SWL at rest"),
    ("tower_top_height", 87.6, "m", "tower top above SWL at rest"),
    ("tower_mass", 249e3, "kg", "tower mass"),
    ("tower_cog", 43.34, "m", "tower centre of gravity above SWL"),
    ("rna_mass", 350e3, "kg", "rotor-nacelle assembly mass"),
    ("rna_cog", 87.6, "m", "RNA centre of gravity above SWL"),
]


class HexsimTurbine(HexsimSlave):
    description = "NREL 5 MW turbine: BEMT tables, ROSCO-style or DISCON controller, wind, loads"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = self.declare
        d("wind_kind", "parameter", 0, "", "0 steady, 1 turbulent, 2 file, 3 steps", "integer")
        d("wind_speed", "parameter", 11.4, "m/s", "mean wind speed at hub height")
        d("turbulence_intensity", "parameter", 0.1, "", "sigma_u / mean at the hub")
        d("wind_seed", "parameter", 1, "", "random seed of the turbulent field", "integer")
        d("wind_direction", "parameter", 0.0, "rad", "direction the wind blows toward, from +x")
        d("wind_file", "parameter", "", "", "TurbSim .bts file (wind_kind 2)", "string")
        d("wind_steps", "parameter", "", "", "'time:speed, ...' (wind_kind 3)", "string")
        d("wind_shear", "parameter", 0.0, "", "power-law shear exponent")
        d("wind_duration", "parameter", 1200.0, "s", "length of the generated field (periodic)")
        d("table_file", "parameter", "", "", "Cp/Ct/Cq table (ROSCO layout); empty: NREL 5 MW",
          "string")  # fmt: skip
        d("controller_kind", "parameter", 0, "", "0 built-in, 1 DISCON library", "integer")
        d("discon_library", "parameter", "", "", "Bladed-style DISCON shared library", "string")
        d("discon_infile", "parameter", "", "", "the controller's input file (DISCON.IN)",
          "string")  # fmt: skip
        d("initial_rotor_speed", "parameter", -1.0, "rad/s", "negative: steady value for the wind")
        for name, val, unit, desc in _TUNING + _TOWER:
            d(name, "parameter", val, unit, desc)
        for name, unit, desc in _POSE:
            d(name, "input", 0.0, unit, desc)
        for name, unit in _LOADS:
            d(name, "output", 0.0, unit, f"aerodynamic {name} about the platform reference point")
        for name, unit, desc in _OUT:
            d(name, "output", 0.0, unit, desc)
        self.model: Turbine | None = None
        self._in_names = [n for n, _, _ in _POSE]
        self._in = self.real_block(self._in_names)  # views of the value store (no copies)
        self._out_vr = self.value_references([n for n, _ in _LOADS] + [n for n, _, _ in _OUT])

    # -- set-up ---------------------------------------------------------------------------------
    def _resolve(self, name: str, value: str) -> Path:
        p = Path(value)
        if not p.is_absolute() and self.resources and not p.is_file():
            q = Path(self.resources) / value
            if q.is_file():
                return q
        if not p.is_file():
            raise HexsimInputError(name, f"file not found: {value}")
        return p

    def initialize(self) -> None:
        kind = int(self.wind_kind)
        if kind not in (0, 1, 2, 3):
            raise HexsimInputError("wind_kind", f"must be 0, 1, 2 or 3, got {kind}")
        speed = check_finite("wind_speed", self.wind_speed)
        if speed < 0:
            raise HexsimInputError("wind_speed", f"must be >= 0, got {speed}")
        direction = check_finite("wind_direction", self.wind_direction)
        shear = check_range("wind_shear", self.wind_shear, -1.0, 1.0)
        for name, _, _, _ in _TUNING + _TOWER:
            check_positive(name, getattr(self, name), allow_zero=name in ("kp_float",))
        if self.tower_base_thickness * 2 >= self.tower_base_diameter:
            raise HexsimInputError("tower_base_thickness", "must be less than half the diameter")
        if self.table_file:
            table = self._resolve("table_file", self.table_file)
        elif self.resources and (Path(self.resources) / TABLE_RESOURCE).is_file():
            table = Path(self.resources) / TABLE_RESOURCE  # this instance's own copy
        else:
            table = DEFAULT_TABLES
        tables = RotorTables.from_file(table)
        spec = TurbineSpec(
            tower_base_diameter=self.tower_base_diameter,
            tower_base_thickness=self.tower_base_thickness,
            tower_top_diameter=self.tower_top_diameter,
            tower_top_thickness=self.tower_top_thickness,
            tower_base=self.tower_base_height,
            tower_top=self.tower_top_height,
            tower_mass=self.tower_mass,
            tower_cog=self.tower_cog,
            rna_mass=self.rna_mass,
            rna_cog=self.rna_cog,
        )
        hub_z = spec.hub_body[2]
        wind = WindSetup(kind=kind, speed=speed, direction=direction, shear=shear, ref_height=hub_z)
        if kind == 1:
            ti = check_range("turbulence_intensity", self.turbulence_intensity, 0.0, 0.99)
            dur = check_positive("wind_duration", self.wind_duration)
            wind.field = generate_turbulence(
                speed, ti, hub_z, int(self.wind_seed), duration=dur, shear=shear
            )
        elif kind == 2:
            if not self.wind_file:
                raise HexsimInputError("wind_file", "required for wind_kind 2")
            wind.field, uhub, zhub = read_bts(self._resolve("wind_file", self.wind_file))
            wind.ref_height = zhub
        elif kind == 3:
            wind.steps = parse_steps(self.wind_steps)
        params = ControllerParams(
            omega_vs=self.omega_vs,
            zeta_vs=self.zeta_vs,
            omega_pc=self.omega_pc,
            zeta_pc=self.zeta_pc,
            kp_float=self.kp_float,
            ps_percent=min(self.ps_percent, 1.0),
            max_pitch_rate=self.max_pitch_rate,
        )
        controller = None
        if int(self.controller_kind) == 1:
            if not self.discon_library:
                raise HexsimInputError("discon_library", "required for controller_kind 1")
            lib = self._resolve("discon_library", self.discon_library)
            infile = self._resolve("discon_infile", self.discon_infile)
            controller = DisconController(lib, infile, spec)
        elif int(self.controller_kind) != 0:
            raise HexsimInputError("controller_kind", "must be 0 (built-in) or 1 (DISCON)")
        self.model = Turbine(tables, spec, wind, params, controller)
        if self.initial_rotor_speed >= 0:
            self.model.rotor_speed = float(self.initial_rotor_speed)
        self.model.set_inputs(self._in.tolist())
        self.model.evaluate()
        self._publish()

    def _publish(self) -> None:
        m = self.model
        self.real_values[self._out_vr] = (*m.loads, m.rotor_speed, m.gen_torque, m.pitch,
                                          m.power_elec, m.thrust, m.wind_hub, m.wind_eff,
                                          m.tower_base_moment, m.tower_base_stress)  # fmt: skip

    # -- stepping -------------------------------------------------------------------------------
    def step(self, t: float, dt: float) -> None:
        m = self.model
        m.set_inputs(self._in.tolist())
        m.step(dt)
        if not math.isfinite(m.rotor_speed) or m.rotor_speed > 10.0:
            raise RuntimeError(f"rotor_speed runaway or non-finite: {m.rotor_speed} rad/s")
        self._publish()

    def get_state(self):
        return self.model.get_state() if self.model else {}

    def set_state(self, state):
        if self.model and state:
            self.model.set_state(state)
            self._publish()
