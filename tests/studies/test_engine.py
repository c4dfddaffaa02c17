"""Sweep engine: stable keys, resume after a kill, 1 vs 2 workers, failing cases recorded."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hexsim_common.errors import HexsimInputError
from orchestrator.studies.demo import demo_cases, oscillator_case
from orchestrator.studies.engine import (
    Case,
    aggregate,
    case_dir,
    is_done,
    read_result,
    result_path,
    run_study,
)

ROOT = Path(__file__).resolve().parents[2]


def test_case_key_is_stable_and_input_sensitive():
    a = Case("s", {"x": 1.0, "y": {"b": 2, "a": [1, 2]}}, version="v")
    b = Case("s", {"y": {"a": [1, 2], "b": 2}, "x": 1.0}, version="v")
    assert a.key == b.key  # key order does not matter
    assert Case("s", {"x": 1.0 + 1e-12, "y": {"b": 2, "a": [1, 2]}}, version="v").key != a.key
    assert Case("s", a.inputs, version="other").key != a.key  # software version is part of it
    assert Case("t", a.inputs, version="v").key != a.key
    with pytest.raises(HexsimInputError, match="finite"):
        Case("s", {"x": float("nan")}).key  # noqa: B018
    with pytest.raises(HexsimInputError, match="plain data"):
        Case("s", {"x": object()}).key  # noqa: B018


def test_results_match_the_analytic_oscillator(tmp_path):
    cases = demo_cases(3, periods=40)
    run = run_study("demo", cases, oscillator_case, tmp_path, n_workers=0, progress=False)
    assert run.failed == [] and len(run.ran) == 3
    for c in cases:
        r = read_result(tmp_path, c.key)
        # RK4 with 200 steps per period after the transient has decayed: 0.1 % of analytic
        assert r["amplitude_m"] == pytest.approx(r["amplitude_ref_m"], rel=1e-3)
        assert r["mean_power_W"] == pytest.approx(r["mean_power_ref_W"], rel=1e-3)


def _bad_and_good_cases():
    cases = demo_cases(4, periods=10)
    bad = Case("demo", {**cases[1].inputs, "mass": -1.0}, label="negative mass")
    return [cases[0], bad, *cases[2:]], bad


def test_failing_case_is_recorded_and_others_continue(tmp_path):
    cases, bad = _bad_and_good_cases()
    run = run_study("demo", cases, oscillator_case, tmp_path, n_workers=0, progress=False)
    assert run.failed == [bad.key]
    assert sum(is_done(tmp_path, c.key) for c in cases) == 3
    rec = json.loads((case_dir(tmp_path) / f"{bad.key}.error.json").read_text())
    assert rec["error_type"] == "HexsimInputError" and "mass" in rec["message"]
    assert rec["inputs"]["mass"] == -1.0 and "Traceback" in rec["traceback"]
    table = aggregate("demo", cases, tmp_path)
    row = table.set_index("key").loc[bad.key]
    assert row["status"] == "error" and "mass: must be > 0" in row["error"]
    # a rerun skips the done cases and tries the failed one again
    again = run_study("demo", cases, oscillator_case, tmp_path, n_workers=0, progress=False)
    assert again.ran == [bad.key] and len(again.skipped) == 3


def test_two_workers_give_the_same_results_as_one(tmp_path):
    cases, bad = _bad_and_good_cases()
    cases = cases + demo_cases(6, periods=30)[1:]
    tables = {}
    for n in (1, 2):
        out = tmp_path / f"w{n}"
        run = run_study("demo", cases, oscillator_case, out, n_workers=n, progress=False)
        assert run.failed == [bad.key]  # the failing case does not stop the others on Dask
        tables[n] = (out / "demo.csv", aggregate("demo", cases, out))
    assert tables[1][0].read_bytes() == tables[2][0].read_bytes()
    assert (tables[1][0].parent / "demo.parquet").exists()
    assert (tables[1][1]["status"] == "ok").sum() == len(cases) - 1


def _pids_of_cases(out: Path) -> set[int]:
    import h5py

    pids = set()
    for p in case_dir(out).glob("*.h5"):
        with h5py.File(p, "r") as f:
            pids.add(int(f.attrs["worker_pid"]))
    return pids


def test_resume_after_kill_runs_only_missing_cases(tmp_path, monkeypatch):
    from orchestrator.studies.engine import software_version

    # pin the code version: others editing the tree mid-test must not change the case keys
    monkeypatch.setenv("HEXSIM_CODE_VERSION", "resume-test")
    software_version.cache_clear()
    n, periods = 12, 1500  # about 0.3 s per case
    cases = demo_cases(n, periods=periods)
    out = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "orchestrator.cli",
        "study",
        "demo",
        "--cases",
        str(n),
        "--periods",
        str(periods),
        "--workers",
        "1",
        "--out",
        str(out),
        "--no-progress",
    ]
    proc = subprocess.Popen(
        cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            done = [c for c in cases if is_done(out, c.key)]
            if len(done) >= 4:
                break
            assert proc.poll() is None, "study ended before it could be killed"
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)  # the client, the scheduler and the worker
    finally:
        proc.wait(timeout=30)
    done_before = {
        c.key: result_path(out, c.key).stat().st_mtime_ns for c in cases if is_done(out, c.key)
    }
    assert 4 <= len(done_before) < n, "kill did not land mid-way"

    run = run_study("demo", cases, oscillator_case, out, n_workers=0, progress=False)
    assert set(run.skipped) == set(done_before)
    assert set(run.ran) == {c.key for c in cases} - set(done_before)
    for key, mtime in done_before.items():  # nothing done was redone
        assert result_path(out, key).stat().st_mtime_ns == mtime
    assert not list(case_dir(out).glob(".*.tmp-*"))
    aggregate("demo", cases, out)

    ref = tmp_path / "uninterrupted"
    run_study("demo", cases, oscillator_case, ref, n_workers=0, progress=False)
    aggregate("demo", cases, ref)
    assert (out / "demo.csv").read_bytes() == (ref / "demo.csv").read_bytes()
    assert cases[0].version == "resume-test"
    software_version.cache_clear()


def test_local_cluster_listens_on_loopback_only():
    from orchestrator.studies.engine import DaskPool

    with DaskPool(n_workers=1) as pool:
        info = pool.client.scheduler_info()
        assert pool.client.scheduler.address.startswith("tcp://127.0.0.1:")
        assert all(w.startswith("tcp://127.0.0.1:") for w in info["workers"])
        assert pool.client.dashboard_link.startswith("http://127.0.0.1:")
        assert all(w["nthreads"] == 1 for w in info["workers"].values())


def test_existing_scheduler_by_address(tmp_path):
    from distributed import LocalCluster

    cases = demo_cases(3, periods=10)
    with LocalCluster(
        n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address="127.0.0.1:0"
    ) as cluster:
        run = run_study(
            "demo",
            cases,
            oscillator_case,
            tmp_path,
            scheduler=cluster.scheduler_address,
            progress=False,
        )
    assert len(run.ran) == 3 and not run.failed
    assert all(is_done(tmp_path, c.key) for c in cases)
