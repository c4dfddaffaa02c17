"""``hexsim compare``: identical runs give zero differences; a changed run is flagged, by its size.

The runs are the baseline hydro model in regular waves (T = 8 s). The model is linear in the wave
height (linear hydrostatics, no drag, PTO damping set by the period only), so a run in H = 2.2 m
has every motion's std 1.1 times, and the PTO powers 1.21 times, those of the run in H = 2 m.
"""

from __future__ import annotations

import pytest

from orchestrator.cli import main
from orchestrator.compare import compare_frames, format_comparison
from orchestrator.results import load_results
from tests.orchestrator.regular_wave_runs import write_regular_wave_run


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("cmp")
    kw = dict(period=8.0, duration=200.0, ramp=20.0)
    return {
        "a": write_regular_wave_run(d / "a.h5", 2.0, **kw),
        "again": write_regular_wave_run(d / "again.h5", 2.0, **kw),
        "higher": write_regular_wave_run(d / "higher.h5", 2.2, **kw),
    }


def test_identical_runs_give_zero_differences(runs, capsys):
    rows = compare_frames([load_results(runs["a"]), load_results(runs["again"])])
    assert len(rows) > 30
    assert all(d == 0.0 for r in rows for d in r.diffs)
    assert not any(r.changed for r in rows)
    assert main(["compare", str(runs["a"]), str(runs["again"])]) == 0
    out = capsys.readouterr().out
    assert "0 of 6 summary figures and 0 of 52 channel statistics changed" in out


def test_a_changed_run_is_flagged_by_its_size(runs, capsys, tmp_path):
    a, b = load_results(runs["a"]), load_results(runs["higher"])
    rows = {r.label: r for r in compare_frames([a, b])}
    for name, unit in (("hydro.z", "m"), ("hydro.pitch", "rad"), ("hydro.flap1_angle", "rad")):
        r = rows[f"{name} std [{unit}]"]
        assert r.changed
        assert r.diffs[0] == pytest.approx(0.1 * r.values[0], rel=0.01)  # linear in H
    power = rows["flap 1 power [W]"]
    assert power.changed and power.diffs[0] == pytest.approx(0.21 * power.values[0], rel=0.01)
    text = format_comparison(list(rows.values()), ["a", "higher"])
    assert any(line.startswith("* flap 1 power [W]") for line in text.splitlines())
    png = tmp_path / "overlay.png"
    assert main(["compare", str(runs["a"]), str(runs["higher"]), "--out", str(png)]) == 1
    assert "* hydro.pitch std [rad]" in capsys.readouterr().out  # exit 1 = changed, as diff
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_compare_needs_two_runs(runs, capsys):
    assert main(["compare", str(runs["a"])]) == 2
    assert "runs: compare needs at least two runs" in capsys.readouterr().err


def test_channels_not_in_every_run_are_listed(runs):
    from orchestrator.compare import channels_not_in_all

    a = load_results(runs["a"])
    b = a.drop(columns=["hydro.yaw"])
    assert channels_not_in_all([a, b]) == ["hydro.yaw"]
    rows = compare_frames([a, b])
    assert not any(r.label.startswith("hydro.yaw") for r in rows)
    text = format_comparison(rows, ["a", "b"], only_some=channels_not_in_all([a, b]))
    assert text.endswith("not compared (not in every run): hydro.yaw")
