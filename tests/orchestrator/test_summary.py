"""Summary figures from a result file with known signals; the paper's Table beside a baseline."""

import math

import numpy as np
import pytest

from orchestrator.results import ResultWriter
from orchestrator.summary import format_summary, summarize


def write(path, name="baseline-0deg", ramp=50.0, complete=True):
    t = np.arange(0.0, 600.0 + 1e-9, 0.02)
    cols = {
        "hydro.flap1_pto_power": 4.7e5 * (1 + np.sin(0.6 * t)) + np.where(t < ramp, 9e9, 0.0),
        "hydro.flap2_pto_power": np.full_like(t, 2e4),
        "hydro.flap3_pto_power": np.full_like(t, 3e4),
        "turbine.power_elec": 3.26e6 + 1e5 * np.cos(0.1 * t),
        "hydro.pitch": np.radians(4.4) * np.sin(0.2 * t) * (t >= ramp)
        + np.radians(20) * (t < ramp),
        "hydro.roll": -np.radians(0.5) * np.cos(0.3 * t) * (t >= ramp),
        "turbine.tower_base_stress": 7.5e7 + 6.5e7 * np.sin(0.05 * t) ** 3,
    }
    meta = {
        "scenario_name": name,
        "start_values": {"hydro": {"ramp_time": ramp}},
        "algorithm": "gauss-seidel",
        "step": 0.02,
    }
    w = ResultWriter(path, list(cols), {}, {}, meta)
    for i in range(t.size):
        w.append([t[i], *(c[i] for c in cols.values())])
    w.close(
        complete,
        "" if complete else "test",
        wall_time_s=6.0,
        fmu_time_s={"hydro": 3.0},
        fmu_init_s={"hydro": 0.5},
    )
    return t, cols


def test_figures_after_the_ramp(tmp_path):
    t, cols = write(tmp_path / "r.h5")
    s = summarize(tmp_path / "r.h5")
    after = t >= 50.0
    assert s["flap_power_W"][0] == pytest.approx(cols["hydro.flap1_pto_power"][after].mean())
    assert s["flap_power_W"][0] == pytest.approx(4.7e5, rel=0.01)  # the ramp's 9e9 left out
    assert s["flap_power_W"][1:] == pytest.approx([2e4, 3e4])
    assert s["wec_power_W"] == pytest.approx(sum(s["flap_power_W"]))
    assert s["turbine_power_W"] == pytest.approx(3.26e6, rel=0.005)
    assert s["pitch_max_deg"] == pytest.approx(4.4, rel=1e-4)  # the ramp's 20 deg left out
    assert s["roll_max_deg"] == pytest.approx(0.5, rel=1e-4)
    assert s["tower_stress_max_Pa"] == pytest.approx(1.4e8, rel=1e-4)
    assert s["tower_stress_mean_Pa"] == pytest.approx(
        cols["turbine.tower_base_stress"][after].mean()
    )
    assert s["duration_s"] == pytest.approx(600.0) and s["wall_time_s"] == 6.0
    assert s["realtime_factor"] == pytest.approx(100.0) and s["complete"] is True


def test_baseline_shows_the_paper_table(tmp_path):
    write(tmp_path / "r.h5", name="baseline-60deg", complete=False)
    text = format_summary(summarize(tmp_path / "r.h5"))
    assert "INCOMPLETE (test)" in text and "paper" in text
    line = next(x for x in text.splitlines() if x.strip().startswith("flap 3 power"))
    assert line.split()[-1] == "0.24"  # the paper's flap 3 at 60 deg
    line = next(x for x in text.splitlines() if x.strip().startswith("roll max"))
    assert line.split()[-2:] == ["0.50", "1.80"]
    other = format_summary(summarize(write(tmp_path / "o.h5", name="mine") and tmp_path / "o.h5"))
    assert "paper" not in other
    assert math.isfinite(summarize(tmp_path / "o.h5")["pitch_max_deg"])
