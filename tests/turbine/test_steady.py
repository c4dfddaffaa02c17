"""Steady operation against the NREL 5 MW OpenFAST figures (TP-500-38060 / public model)."""

import math
import tomllib

import pytest

from turbine_fmu.controller import ControllerParams
from turbine_fmu.steady import rpm, steady_point
from turbine_fmu.tables import DATA

REF = tomllib.loads((DATA / "nrel5mw_reference.toml").read_text())
RATED = 5.0e6
# the OpenFAST thrust is the low-speed-shaft force: aerodynamic thrust + rotor weight along the
# 5-deg tilted shaft (110 t, TP-500-38060 Table 1-1); our `thrust` output is aerodynamic only
SHAFT_WEIGHT = 110e3 * 9.81 * math.sin(math.radians(5.0))
# the reference turbine's controller (Jonkman et al. 2009) has no peak shaving (default 0.85)
REFERENCE = ControllerParams(ps_percent=1.0)


@pytest.mark.parametrize("row", REF["steady"], ids=lambda r: f"{r[0]:g}ms")
def test_steady_against_openfast(tables, row):
    v, rpm_ref, pitch_ref, p_ref, t_ref = row
    s = steady_point(tables, v, params=REFERENCE)
    p_tol = 0.05 if v < REF["rated_wind_ms"] else 0.01
    assert s.power_elec == pytest.approx(p_ref * 1e3, rel=p_tol)
    assert rpm(s.rotor_speed) == pytest.approx(rpm_ref, rel=0.03)
    assert math.degrees(s.pitch) == pytest.approx(pitch_ref, abs=1.5)
    assert (s.thrust + SHAFT_WEIGHT) / 1e3 == pytest.approx(t_ref, rel=0.08)


def test_rated_power_reached_at_11_4(tables):
    """Rated wind: the lowest speed with 99.5 % of rated power, found by bisection."""
    lo, hi = 10.0, 13.0
    assert steady_point(tables, lo, params=REFERENCE).power_elec < 0.995 * RATED
    assert steady_point(tables, hi, params=REFERENCE).power_elec >= 0.995 * RATED
    while hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        if steady_point(tables, mid, params=REFERENCE).power_elec >= 0.995 * RATED:
            hi = mid
        else:
            lo = mid
    assert hi == pytest.approx(REF["rated_wind_ms"], abs=0.5)


@pytest.mark.parametrize("row", REF["rotor_speed_below_rated"], ids=lambda r: f"{r[0]:g}ms")
def test_rotor_speed_below_rated_against_jonkman(tables, row):
    """Regions 1 1/2 and 2: the steady rotor speed within 3 % of the NREL 5 MW table (5 m/s:
    7.51 rpm, held up by the region-1 1/2 torque line above the 670-rpm generator cut-in)."""
    v, rpm_ref = row
    assert rpm(steady_point(tables, v, 200.0, params=REFERENCE).rotor_speed) == pytest.approx(
        rpm_ref, rel=0.03
    )


def test_region_one_and_a_half_from_a_slow_start(tables):
    """Started well below its steady speed at 5 m/s, the rotor runs up onto the region-1 1/2 line
    (not onto the optimum-TSR 5.7 rpm of region 2) and stays there."""
    from turbine_fmu.turbine import Turbine, WindSetup

    tb = Turbine(tables, wind=WindSetup(speed=5.0))
    tb.rotor_speed = 0.55  # 5.25 rpm: generator below cut-in, no torque
    for _ in range(int(200 / 0.02)):
        tb.step(0.02)
    assert rpm(tb.rotor_speed) == pytest.approx(7.506, rel=0.03)
    gen_rpm = rpm(tb.rotor_speed) * 97.0
    assert REF["generator_cut_in_rpm"] < gen_rpm < REF["region2_start_rpm"]
