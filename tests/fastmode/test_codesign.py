"""Study co-design: the Pareto filter on a known set, and a 3-design run end to end."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fastmode.codesign import main, pareto_mask


@pytest.mark.independent
def test_pareto_mask_known_front():
    # maximise column 0, minimise column 1
    v = np.array([[1.0, 1.0], [2.0, 2.0], [2.0, 1.0], [0.5, 0.5], [1.5, 3.0]])
    assert pareto_mask(v, ["max", "min"]).tolist() == [False, False, True, True, False]


@pytest.mark.smoke
def test_codesign_study_runs(tmp_path, capsys):
    assert main(["--n", "3", "--out", str(tmp_path)]) == 0
    t = pd.read_csv(tmp_path / "co-design.csv")
    assert len(t) == 3 and t["pareto"].any()
    assert (t["wec_power_W"] > 0).all() and (t["tower_del_Nm"] > 0).all()
    assert (tmp_path / "pareto.png").is_file()


@pytest.mark.regression
def test_cached_design_equals_uncached():
    """The per-hull caches (steady rotor states, Morison term, chaos spectra, hydro coefficients,
    controller) change no figure: a design evaluated after another equals it evaluated cold."""
    from fastmode import api, turbine
    from fastmode.codesign import evaluate_design, samples
    from orchestrator.scenarios import load_scenario

    scen = load_scenario("baseline-0deg")
    a, b = samples(2, seed=5)

    def cold(design):
        for memo in (api._CTL, api._PLANT, api._HYDRO, api._GRID, turbine._STEADY):
            memo.clear()
        return evaluate_design(scen, design)

    ref = cold(a)
    cold(b)
    warm = evaluate_design(scen, a)  # the caches hold b's and the hull's entries
    assert warm.keys() == ref.keys()
    for k in ref:
        assert warm[k] == pytest.approx(ref[k], rel=1e-12, abs=0.0), k


@pytest.mark.independent
def test_batches_keep_every_design_in_order():
    from fastmode.codesign import batches

    parts = batches(list(range(101)), workers=2)
    assert [d for p in parts for d in p] == list(range(101))
    assert len(parts) == 15 and max(map(len, parts)) == 7  # ceil(101 / 16) per batch
