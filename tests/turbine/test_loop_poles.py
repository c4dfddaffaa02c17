"""Closed-loop poles of the built-in controller against its tuning targets (issue 20).

The rotor is linearised independently of the controller's tuning code: a rigid drivetrain,
J dOmega/dt = Q_aero(Omega, beta, v) - N_g T_gen, with J the NREL 5 MW definition (rotor
38 677 040 kg m^2 + 97^2 x generator 534.116 kg m^2, Jonkman et al. 2009, table 5-1) and
Q_aero = 1/2 rho pi R^2 v^3 C_p(lambda, beta) / Omega from a cubic spline of a C_p table, whose
analytic derivatives give dQ/dOmega and dQ/dbeta. Closing the PI loop on the generator speed
(integral x of the speed error):

- pitch (region 3, constant-power generator: d(-N_g T_gen)/dOmega = +P/Omega^2):
  J x'' = (dQ/dOmega + P/Omega^2) x' + dQ/dbeta N_g (k_p x' + k_i x)
- torque (region 2 1/2 at rated speed on the optimal TSR, fine pitch):
  J x'' = dQ/dOmega x' - N_g^2 (k_p,vs x' + k_i,vs x)

whose roots, with the gains the controller schedules at the operating pitch, must have the
natural frequency and damping ratio it was tuned to (ROSCO places them exactly at each operating
point). Two C_p tables: the shipped hexsim one (the controller's own: the loop algebra, the
schedule interpolation and the gearbox factors), and ROSCO's CCBlade table of the NREL
5 MW (tests/data/rosco_nrel5mw: the poles on another aerodynamic model of the same rotor).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import RectBivariateSpline
from scipy.optimize import brentq

from turbine_fmu.controller import BuiltinController, ControllerParams
from turbine_fmu.spec import TurbineSpec
from turbine_fmu.tables import DEFAULT_TABLES, RotorTables, read_tables

ROSCO_TABLE = Path(__file__).resolve().parents[1] / "data/rosco_nrel5mw/Cp_Ct_Cq.NREL5MW.txt"
# NREL 5 MW (Jonkman et al. 2009): inertias, gearbox, rated speed and power, efficiency
J = 38_677_040.0 + 97.0**2 * 534.116  # kg m^2 about the low-speed shaft
NG, OMEGA_R = 97.0, 12.1 * math.pi / 30
P_MECH = 5.0e6 / 0.944
RHO, R = 1.225, 63.0
WIND = 16.0  # m/s, the above-rated operating point checked


class Rotor:
    """Aerodynamic torque of a C_p table and its partial derivatives (cubic spline)."""

    def __init__(self, path: Path):
        t = read_tables(path)
        self.cp = RectBivariateSpline(t.tsr, t.pitch, t.cp, kx=3, ky=3)

    def _q(self, v, om, beta, dl=0, db=0):
        return float(self.cp(om * R / v, beta, dx=dl, dy=db)[0, 0])

    def torque(self, v, om, beta):
        return 0.5 * RHO * math.pi * R**2 * v**3 * self._q(v, om, beta) / om

    def dq_domega(self, v, om, beta):
        c = 0.5 * RHO * math.pi * R**2 * v**3
        return c * (self._q(v, om, beta, dl=1) * R / v / om - self._q(v, om, beta) / om**2)

    def dq_dbeta(self, v, om, beta):
        return 0.5 * RHO * math.pi * R**2 * v**3 * self._q(v, om, beta, db=1) / om

    def rated_pitch(self, v):
        """The pitch at which the rotor at rated speed gives the rated mechanical power."""
        return brentq(lambda b: self.torque(v, OMEGA_R, b) * OMEGA_R - P_MECH, 0.0, 0.6)

    def optimal_tsr(self):
        lam = np.linspace(4.0, 11.0, 1401)
        return float(lam[np.argmax(self.cp(lam, 0.0)[:, 0])])


def _wn_zeta(a1: float, a0: float) -> tuple[float, float]:
    """Natural frequency and damping ratio of s^2 + a1 s + a0 (from its roots)."""
    s = np.roots([1.0, a1, a0])
    wn = float(np.sqrt(np.prod(s).real))
    return wn, float(-np.sum(s).real / (2 * wn))


TUNINGS = {"default": ControllerParams(), "paper": ControllerParams.paper()}
# tolerances: the tuning differentiates the bilinear table over +-0.25 deg (one cell's slope),
# the test a smooth spline: measured 2.4 % on the default zeta_pc (0.717), 0.5 % elsewhere; the
# ROSCO table is another BEM of the rotor: measured within 1.6 %
TABLES = {"hexsim": (DEFAULT_TABLES, 0.03), "rosco": (ROSCO_TABLE, 0.05)}


@pytest.fixture(scope="module", params=list(TUNINGS))
def controller(request):
    tables, tuning = RotorTables.from_file(), TUNINGS[request.param]
    return request.param, BuiltinController(tables, TurbineSpec(), tuning)


@pytest.mark.independent
@pytest.mark.parametrize("table", list(TABLES))
def test_pitch_loop_poles_at_16_m_s_are_the_tuning_targets(controller, table):
    name, ctrl = controller
    path, tol = TABLES[table]
    rotor, p = Rotor(path), ctrl.p
    beta = rotor.rated_pitch(WIND)
    kp, ki = ctrl._kp(beta), ctrl._ki(beta)  # the gains the schedule gives at that pitch
    # the generator runs at constant power above rated: its torque falls with speed (the paper
    # tuning leaves this pole out of its gains: its zeta_pc then lands 2 % low, 4.99 for 5.1)
    a = rotor.dq_domega(WIND, OMEGA_R, beta) + P_MECH / OMEGA_R**2
    b = rotor.dq_dbeta(WIND, OMEGA_R, beta)
    wn, zeta = _wn_zeta(-(a + b * NG * kp) / J, -b * NG * ki / J)
    print(
        f"{name} tuning, {table} table: pitch {math.degrees(beta):.2f} deg, "
        f"wn {wn:.4f} rad/s (target {p.omega_pc}), zeta {zeta:.3f} (target {p.zeta_pc})"
    )
    assert wn == pytest.approx(p.omega_pc, rel=tol)
    assert zeta == pytest.approx(p.zeta_pc, rel=tol)


@pytest.mark.independent
@pytest.mark.parametrize("table", list(TABLES))
def test_torque_loop_poles_in_region_2_5_are_the_tuning_targets(controller, table):
    name, ctrl = controller
    path, tol = TABLES[table]
    rotor, p, t = Rotor(path), ctrl.p, ctrl.tuning
    v = OMEGA_R * R / rotor.optimal_tsr()
    a = rotor.dq_domega(v, OMEGA_R, 0.0)
    wn, zeta = _wn_zeta((NG**2 * t.kp_vs - a) / J, NG**2 * t.ki_vs / J)
    print(
        f"{name} tuning, {table} table: region 2.5 at {v:.2f} m/s, "
        f"wn {wn:.4f} rad/s (target {p.omega_vs}), zeta {zeta:.3f} (target {p.zeta_vs})"
    )
    assert wn == pytest.approx(p.omega_vs, rel=tol)
    assert zeta == pytest.approx(p.zeta_vs, rel=tol)
