"""The real system: hydro, turbine and mooring FMUs coupled through the master.

Skipped while one of the three FMUs cannot be built. Default tests use shortened runs; the
issue's full checks (600 s baseline, h halving) are marked slow.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator import hexplatform as hx
from orchestrator.results import load_results
from orchestrator.runner import run_scenario
from orchestrator.scenarios import load_scenario
from orchestrator.summary import summarize


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    d = tmp_path_factory.mktemp("realfmus")
    try:
        return hx.build_all(d)
    except Exception as exc:  # noqa: BLE001 - the FMUs are other issues' work in progress
        pytest.skip(f"the three FMUs cannot be built yet: {exc}")


def _run(system, tmp_path, name, tag, **kw):
    scen = load_scenario(name, duration=kw.pop("duration", None), step=kw.pop("step", None))
    for k, v in kw.items():
        setattr(scen, k, v)
    out = Path(tmp_path) / f"{name}-{tag}.h5"
    res = run_scenario(scen, out, system=system)
    assert res.complete, res.stop_reason
    return load_results(out), summarize(out)


POSE = ["hydro.x", "hydro.y", "hydro.z", "hydro.roll", "hydro.pitch", "hydro.yaw"]


def test_still_water_stays_at_rest(system, tmp_path):
    df, s = _run(system, tmp_path, "still-water", "gs", duration=60.0)
    translations = df[POSE[:3]].abs().to_numpy().max()
    rotations = df[POSE[3:]].abs().to_numpy().max()
    assert translations < 0.01, df[POSE[:3]].abs().max()  # m (measured 1.3 mm heave)
    assert rotations < math.radians(0.1), df[POSE[3:]].abs().max()
    flaps = [c for c in df.columns if c.startswith("hydro.flap") and c.endswith("_angle")]
    assert flaps and df[flaps].abs().to_numpy().max() < math.radians(0.1)


def _figures(s):
    return {
        "flap1": s["flap_power_W"][0],
        "wec": s["wec_power_W"],
        "turbine": s["turbine_power_W"],
        "pitch": s["pitch_max_deg"],
    }


def _agree(a, b, rel):
    for k in a:
        assert a[k] == pytest.approx(b[k], rel=rel), (k, a[k], b[k])


def test_jacobi_and_gauss_seidel_agree_short(system, tmp_path):
    # 150 s (100 s after the ramp): mean powers within 1 %; the maximum pitch is one peak of a
    # short record, within 2 % (measured 0.1 % and 1.0 %; over 600 s: 0.1 % and 0.6 %)
    _, gs = _run(system, tmp_path, "baseline-0deg", "gs", duration=150.0)
    _, ja = _run(system, tmp_path, "baseline-0deg", "ja", duration=150.0, algorithm="jacobi")
    a, b = _figures(ja), _figures(gs)
    pitch_a, pitch_b = a.pop("pitch"), b.pop("pitch")
    _agree(a, b, rel=0.01)
    assert pitch_a == pytest.approx(pitch_b, rel=0.02)


@pytest.mark.slow
def test_jacobi_and_gauss_seidel_agree_full_baseline(system, tmp_path):
    _, gs = _run(system, tmp_path, "baseline-0deg", "gs")
    _, ja = _run(system, tmp_path, "baseline-0deg", "ja", algorithm="jacobi")
    _agree(_figures(ja), _figures(gs), rel=0.01)


@pytest.mark.slow
def test_halving_the_step_full_baseline(system, tmp_path):
    _, gs = _run(system, tmp_path, "baseline-0deg", "gs")
    _, half = _run(system, tmp_path, "baseline-0deg", "half", step=0.01)
    _agree(_figures(half), _figures(gs), rel=0.01)


def test_fmpy_ssp_master_runs_our_system(system, tmp_path):
    from orchestrator.crosscheck import fmpy_ssp_run

    scen = load_scenario("baseline-0deg", duration=30.0)
    scen.algorithm = "jacobi"
    theirs = fmpy_ssp_run(system, scen, tmp_path / "w")
    ours, _ = _run(system, tmp_path, "baseline-0deg", "ja", duration=30.0, algorithm="jacobi")
    fine, _ = _run(
        system, tmp_path, "baseline-0deg", "ja-fine", duration=60.0, step=0.01, algorithm="jacobi"
    )
    t = ours.index.to_numpy()[1:]
    for col in ("hydro.pitch", "hydro.x", "turbine.power_elec"):
        mine = ours[col].to_numpy()[1:]
        coupling = np.abs(np.interp(t, fine.index, fine[col]) - mine).max()
        diff = np.abs(np.interp(t, theirs.index, theirs[col]) - mine).max()
        scale = np.abs(mine).max()
        assert diff <= 2 * coupling + 1e-3 * scale, (col, diff, coupling, scale)
