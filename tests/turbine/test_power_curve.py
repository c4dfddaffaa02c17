"""Study power-curve: table, figure, study.json, and the AEP integrals against closed forms."""

import json
import math

import numpy as np
import pytest

from turbine_fmu.power_curve import main, series_aep, weibull_aep, weibull_scale_from_mean


def test_weibull_aep_of_a_step_curve_is_closed_form():
    """P = P0 between a and b (cut-in 3, cut-out 25): AEP = 8760 P0 (e^-(a/C)^k - e^-(b/C)^k)."""
    v = np.array([3.0, 25.0])
    p0 = 2.0e6
    k, c = 2.0, 9.0
    expected = 8760 * p0 * (math.exp(-((3 / c) ** k)) - math.exp(-((25 / c) ** k)))
    assert weibull_aep(v, np.array([p0, p0]), k, c) == pytest.approx(expected, rel=1e-4)


def test_series_aep_and_scale():
    v = np.array([3.0, 25.0])
    p = np.array([0.0, 5e6])
    series = np.array([2.0, 14.0, 26.0, 25.0])  # outside cut-in/out: zero
    expected = 8760 * (0 + 5e6 * 11 / 22 + 0 + 5e6) / 4
    assert series_aep(v, p, series) == pytest.approx(expected)
    assert weibull_scale_from_mean(8.0, 2.0) == pytest.approx(8.0 / (math.sqrt(math.pi) / 2))


def test_study_writes_table_figure_and_summary(tmp_path):
    series = tmp_path / "wind.csv"
    series.write_text("time,wind\n0,8\n1,12\n2,30\n")
    rc = main(["--out", str(tmp_path / "pc"), "--speeds", "8,11,12,15", "--duration", "120",
               "--wind-series", str(series)])  # fmt: skip
    assert rc == 0
    out = tmp_path / "pc"
    lines = (out / "power_curve.csv").read_text().splitlines()
    assert lines[0].startswith("wind_ms,rotor_rpm,pitch_deg") and len(lines) == 5
    assert (out / "power_curve.png").stat().st_size > 10_000
    s = json.loads((out / "study.json").read_text())
    assert s["rated_wind_ms"] == pytest.approx(11.4, abs=0.5)
    assert 0 < s["capacity_factor_weibull"] < 1
    p8 = float(lines[1].split(",")[4]) * 1e3
    assert s["aep_series_GWh"] * 1e9 == pytest.approx(8760 * (p8 + 5e6 + 0) / 3, rel=1e-3)


def test_bad_options_exit_code(tmp_path):
    assert main(["--out", str(tmp_path), "--speeds=-1,2"]) == 2
    assert main(["--out", str(tmp_path), "--wind-series", str(tmp_path / "none.txt")]) == 2
