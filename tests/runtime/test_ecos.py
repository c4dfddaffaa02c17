"""The SSP system (fmus/hexplatform.ssp) in ecos, which steps the FMUs on worker threads, without
OPENBLAS_NUM_THREADS set: it runs to the end every time, with results equal to hexsim's master
in Jacobi mode (the ecos CLI's CSV holds 6 significant digits; its Python API gives full
precision: agreement within 1e-10). Skipped without ecos (pip install ecospy) or libtbb12 (apt)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.runtime.ecos_run import (
    ecos_binary,
    max_rel_diff,
    run_ecos,
    run_ecospy,
    run_master,
    tbb_missing,
)

ROOT = Path(__file__).resolve().parents[2]
H = 0.02

pytestmark = [
    pytest.mark.skipif(ecos_binary() is None, reason="ecos (ecospy) not installed"),
    pytest.mark.skipif(tbb_missing(), reason="ecos needs libtbb12 (apt-get install libtbb12)"),
]


@pytest.fixture(scope="module")
def master_60(ssp):
    return run_master(ssp, 60.0, H)[0]


def _cli_runs(ssp: Path, master, runs: int, stop: float, tmp: Path) -> None:
    ref = master[master.index <= stop + 1e-9]
    for k in range(runs):
        df, p = run_ecos(ssp, stop, H, tmp / f"run{k}")
        assert p.returncode == 0, (k, p.returncode, p.stdout[-1000:], p.stderr[-1000:])
        # rows at t = 0 .. stop - h or stop (ecos ends when its summed time reaches stop)
        assert len(df) in (round(stop / H), round(stop / H) + 1), (k, len(df))
        np.testing.assert_allclose(df.index, ref.index[: len(df)], rtol=0, atol=1e-9)
        # the CSV's 6 significant digits: relative 1e-5 of each column's scale. Row t = 0 is
        # left out: ecos logs the outputs of initialisation before its first exchange of inputs
        worst, col, n = max_rel_diff(df.iloc[1:], ref.iloc[1:])
        assert n == len(df) - 1 and worst < 1e-5, (k, worst, col)


def _api_run(ssp: Path, master, stop: float, tmp: Path) -> None:
    names = [c for c in master.columns if c.split(".")[0] in ("hydro", "turbine", "mooring")]
    df = run_ecospy(ssp, stop, H, names, tmp)
    assert not hasattr(df, "returncode"), (df.returncode, df.stderr[-2000:])
    ref = master.iloc[1 : len(df) + 1]
    np.testing.assert_allclose(df.index, ref.index, rtol=0, atol=1e-9)
    worst, col, n = max_rel_diff(df.set_axis(ref.index), ref)
    assert n == len(ref) and worst <= 1e-10, (worst, col)


def test_ecos_cli_runs_and_agrees(ssp, master_60, tmp_path):
    _cli_runs(ssp, master_60, 2, 10.0, tmp_path)


def test_ecos_api_agrees_within_1e_10(ssp, master_60, tmp_path):
    _api_run(ssp, master_60, 60.0, tmp_path)


@pytest.mark.slow
def test_ecos_cli_20_runs_of_60_s(ssp, master_60, tmp_path):
    _cli_runs(ssp, master_60, 20, 60.0, tmp_path)
