"""Steady operation against the NREL 5 MW OpenFAST figures (TP-500-38060 / public model)."""

import math
import tomllib

import pytest

from turbine_fmu.steady import rpm, steady_point
from turbine_fmu.tables import DATA

REF = tomllib.loads((DATA / "nrel5mw_reference.toml").read_text())
RATED = 5.0e6
# the OpenFAST thrust is the low-speed-shaft force: aerodynamic thrust + rotor weight along the
# 5-deg tilted shaft (110 t, TP-500-38060 Table 1-1); our `thrust` output is aerodynamic only
SHAFT_WEIGHT = 110e3 * 9.81 * math.sin(math.radians(5.0))


@pytest.mark.parametrize("row", REF["steady"], ids=lambda r: f"{r[0]:g}ms")
def test_steady_against_openfast(tables, row):
    v, rpm_ref, pitch_ref, p_ref, t_ref = row
    s = steady_point(tables, v)
    p_tol = 0.05 if v < REF["rated_wind_ms"] else 0.01
    assert s.power_elec == pytest.approx(p_ref * 1e3, rel=p_tol)
    assert rpm(s.rotor_speed) == pytest.approx(rpm_ref, rel=0.03)
    assert math.degrees(s.pitch) == pytest.approx(pitch_ref, abs=1.5)
    assert (s.thrust + SHAFT_WEIGHT) / 1e3 == pytest.approx(t_ref, rel=0.08)


def test_rated_power_reached_at_11_4(tables):
    """Rated wind: the lowest speed with 99.5 % of rated power, found by bisection."""
    lo, hi = 10.0, 13.0
    assert steady_point(tables, lo).power_elec < 0.995 * RATED
    assert steady_point(tables, hi).power_elec >= 0.995 * RATED
    while hi - lo > 0.05:
        mid = 0.5 * (lo + hi)
        if steady_point(tables, mid).power_elec >= 0.995 * RATED:
            hi = mid
        else:
            lo = mid
    assert hi == pytest.approx(REF["rated_wind_ms"], abs=0.5)
