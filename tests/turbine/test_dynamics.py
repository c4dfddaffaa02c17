"""Controller dynamics: a wind step 10 -> 14 m/s, floating feedback under prescribed pitch."""

import math

import numpy as np
import pytest

from turbine_fmu.controller import ControllerParams
from turbine_fmu.turbine import Turbine, WindSetup

DT = 0.02
OM_RATED = 12.1 * math.pi / 30
# the loops configured here, not taken from the defaults (tuned elsewhere): the paper's values
LOOPS = dict(omega_vs=0.12, zeta_vs=1.5, omega_pc=0.33, zeta_pc=5.1, kp_float=0.0)
# NREL 5 MW (TP-500-38060 Table 1-1 / 5-1): generator efficiency, rated generator speed 1173.7 rpm
ETA_GEN, GEN_RATED = 0.944, 1173.7 * math.pi / 30


def _run_step(tables, params=None):
    tb = Turbine(tables, wind=WindSetup(kind=3, steps=[(0.0, 10.0), (50.0, 14.0)]), params=params)
    rec = []
    for _ in range(int(200 / DT)):
        tb.step(DT)
        rec.append((tb.t, tb.rotor_speed, tb.pitch, tb.power_elec, tb.gen_torque))
    return np.array(rec)


def test_wind_step_10_to_14(tables):
    r = _run_step(tables)
    t, om, pitch = r[:, 0], r[:, 1], r[:, 2]
    before = t < 50
    # below rated before the step: speed under rated, fine pitch
    assert om[before][-1] < OM_RATED and pitch[before][-1] == pytest.approx(0.0, abs=1e-6)
    # overshoot of the rotor speed bounded: 20 % of rated with the default (floating) tuning,
    # below the supervisor's 25 % over-speed trip (measured 16.3 %; the paper's stiffer pitch loop
    # 11 %: its bound is checked in test_paper_tuning_step_overshoot)
    assert om.max() < 1.20 * OM_RATED
    # the pitch loop settles within 60 s: after t = 110 s the speed stays within 2 % of rated and
    # the pitch within 0.25 deg of its final value, with the power at rated within 1 %
    late = t >= 110
    assert np.all(np.abs(om[late] / OM_RATED - 1) < 0.02)
    assert np.all(np.abs(np.degrees(pitch[late] - pitch[-1])) < 0.25)
    assert np.all(np.abs(r[late, 3] / 5e6 - 1) < 0.01)
    # and the final pitch is the steady 14 m/s pitch (OpenFAST-like range 8-9 deg)
    assert 7.5 < math.degrees(pitch[-1]) < 9.5


def test_paper_tuning_step_overshoot(tables):
    r = _run_step(tables, ControllerParams.paper())
    assert r[:, 1].max() < 1.15 * OM_RATED
    assert np.all(np.abs(r[r[:, 0] >= 110, 1] / OM_RATED - 1) < 0.02)


def test_pitch_rate_limit_respected(tables):
    r = _run_step(tables, ControllerParams(**LOOPS, max_pitch_rate=math.radians(8.0)))
    rate = np.abs(np.diff(r[:, 2])) / DT
    assert rate.max() <= math.radians(8.0) * (1 + 1e-9)
    # the sudden step makes the limit bind (~2 s at 8 deg/s), so the check above is exercised
    assert np.count_nonzero(rate > 0.999 * math.radians(8.0)) >= 25


def _prescribed_motion(tables, kp_float, dof=4, v=16.0, amp=0.005, period=25.0, **tuning):
    """Sinusoidal platform motion in ``dof`` (0 surge [m], 4 pitch [rad]); returns the
    aerodynamic damping of the motion (load in that dof against its velocity) and the
    blade-pitch oscillation (std) once periodic. ``tuning``: ControllerParams (default: the
    paper's loops)."""
    params = ControllerParams.paper(**tuning, kp_float=kp_float)
    tb = Turbine(tables, wind=WindSetup(speed=v), params=params)
    w = 2 * math.pi / period
    rec = []
    for _ in range(int(300 / DT)):
        t = tb.t
        u = [0.0] * 18
        u[dof], u[dof + 6], u[dof + 12] = (
            amp * math.sin(w * t),
            amp * w * math.cos(w * t),
            -amp * w * w * math.sin(w * t),
        )
        tb.set_inputs(u)
        tb.step(DT)
        rec.append((u[dof + 6], tb.loads[dof], tb.pitch))
    r = np.array(rec)[int(100 / DT) :]
    damping = -np.sum(r[:, 1] * r[:, 0]) / np.sum(r[:, 0] ** 2)
    return damping, r[:, 2].std()


def test_floating_feedback_damps_platform_pitch(tables):
    c0, _ = _prescribed_motion(tables, 0.0)
    c1, _ = _prescribed_motion(tables, 0.1)
    c3, _ = _prescribed_motion(tables, 0.31)
    # above rated the speed loop makes the rotor's aerodynamic damping of platform pitch negative
    # (constant power: dT/dv ~ -T/v): quasi-steady estimate -(T/v) h^2 = -(515 kN/16) 90^2
    assert c0 == pytest.approx(-515e3 / 16 * 90**2, rel=0.25)
    # the feedback on the hub's fore-aft velocity (~90 m x pitch rate) raises that damping
    # with its gain; the paper's K_v = 0.31 s/m takes back 23 % of it (measured; the stiff
    # pitch loop, zeta_pc = 5.1, keeps the rest)
    assert c0 < c1 < c3
    assert (c3 - c0) / abs(c0) > 0.15


@pytest.mark.parametrize("v", [12.5, 13.0, 18.0, 25.0])
def test_default_tuning_damps_platform_pitch(tables, v):
    """At the coupled platform's pitch period (~17 s) the default tuning (pitch loop at 0.2 rad/s,
    below the pitch mode, constant-power pole in the gains) leaves the rotor damping platform
    pitch, where the paper's tuning gives negative damping near rated; bounded above by the
    frozen-controller damping (pitch and rotor speed held): dT/dv at the operating point x h^2."""
    names = ("omega_vs", "zeta_vs", "omega_pc", "zeta_pc", "pc_const_power_pole")
    tuning = {k: getattr(ControllerParams(), k) for k in names}
    c, _ = _prescribed_motion(tables, 0.0, v=v, period=17.0, **tuning)
    tb = Turbine(tables, wind=WindSetup(speed=v))
    om, beta = tb.rotor_speed, tb.pitch
    dv = 0.05
    ct = [tables.lookup(om * 63.0 / u, beta)[1] * u * u for u in (v - dv, v + dv)]
    frozen = 0.5 * 1.225 * math.pi * 63.0**2 * (ct[1] - ct[0]) / (2 * dv) * tb.hub_b[2] ** 2
    assert 0.0 < c < 1.2 * frozen
    if v <= 13.0:
        c_paper, _ = _prescribed_motion(tables, 0.31, v=v, period=17.0)
        assert c_paper < 0.0


@pytest.mark.independent
def test_torque_rate_and_saturation_limits(tables):
    """Both limits made active in the 10 -> 14 m/s step (which with ROSCO's 40 kN m/s and
    47.4 kN m peaks at 15.4 kN m/s and 43.1 kN m): 4 kN m/s and 41 kN m, under the rated 43.09."""
    t_max, rate_max = 41000.0, 4000.0
    r = _run_step(tables, ControllerParams(**LOOPS, max_torque=t_max, max_torque_rate=rate_max))
    rate = np.abs(np.diff(r[:, 4])) / DT
    # the rate limit binds (for >= 0.5 s) and is never exceeded
    assert rate.max() == pytest.approx(rate_max, rel=1e-9)
    assert np.count_nonzero(rate > 0.999 * rate_max) >= 25
    # the torque saturates and stays at its maximum once above rated
    assert r[:, 4].max() == pytest.approx(t_max, rel=1e-12)
    np.testing.assert_allclose(r[r[:, 0] > 150.0, 4], t_max, rtol=1e-9)
    # with the torque held below rated the pitch loop holds the rated generator speed, so the
    # power is eta T_max w_g = 4.757 MW, not 5 MW
    assert r[-1, 3] == pytest.approx(ETA_GEN * t_max * GEN_RATED, rel=2e-3)


def test_peak_shaving_caps_thrust(tables):
    from turbine_fmu.steady import steady_point

    off = ControllerParams(ps_percent=1.0)
    free = steady_point(tables, 11.0, params=off)
    shaved = steady_point(tables, 11.0, params=ControllerParams(ps_percent=0.8))
    peak = max(steady_point(tables, v, params=off).thrust for v in (10.8, 11.0, 11.2))
    # thrust kept at 80 % of the unconstrained peak (within 3 %), by pitching above fine pitch
    assert shaved.thrust == pytest.approx(0.8 * peak, rel=0.03)
    # free: fine pitch, but for the set-point smoother's neutral equilibrium in region 2.5
    # (pitch / 0.524 = ss_pc_gain x torque deficit: 0.13 deg here)
    assert shaved.pitch > math.radians(1.0) and free.pitch < math.radians(0.2)
    assert shaved.power_elec < free.power_elec
