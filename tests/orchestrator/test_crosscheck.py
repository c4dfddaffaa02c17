"""The same SSP file in FMPy's own SSP master agrees with ours within the coupling error."""

import numpy as np
import pytest

from orchestrator.crosscheck import fmpy_ssp_run
from orchestrator.results import load_results
from orchestrator.runner import run_scenario
from orchestrator.scenarios import parse_scenario

SCEN = """
name = "osc-x"
duration = 10.0
step = 0.01
algorithm = "jacobi"
[parameters]
"mass1.x0" = 1.0
[output]
variables = ["*"]
"""


def test_fmpy_ssp_master_agrees(osc_ssp, tmp_path):
    scen = parse_scenario(SCEN)
    theirs = fmpy_ssp_run(osc_ssp, scen, tmp_path / "w")
    run_scenario(scen, tmp_path / "r.h5", system=osc_ssp)
    ours = load_results(tmp_path / "r.h5")
    t = ours.index.to_numpy()[1:]
    x1_theirs = np.interp(t, theirs.index, theirs["mass1.x"])
    x1_ours = ours["mass1.x"].to_numpy()[1:]
    diff = np.abs(x1_theirs - x1_ours).max()
    # coupling error of Jacobi at h = 0.01 s: ours vs the analytic answer
    w2 = np.sqrt(2.0)
    exact = 0.5 * (np.cos(t) + np.cos(w2 * t))
    coupling = np.abs(x1_ours - exact).max()
    assert 0.0 < coupling < 0.04
    assert diff < 0.5 * coupling, (diff, coupling)  # measured: 0.0074 vs 0.0215
    # and FMPy's own error against the analytic answer is the same as ours within 10 %
    assert np.abs(x1_theirs - exact).max() == pytest.approx(coupling, rel=0.1)
    # FMPy starts from zero connector values: bodies start moving one step late in its run
    assert {"mass1.x", "mass2.v", "spring.F1"} <= set(theirs.columns)
