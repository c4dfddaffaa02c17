"""Checkpoint and restart (issue #15).

The real system (hydro, turbine, mooring; JONSWAP waves, turbulent wind), 20 s with a checkpoint
every 5 s: a ``hexsim run`` killed with SIGKILL (or stopped with SIGTERM) after a checkpoint and
resumed gives a file whose every /timeseries dataset is bit-identical to an uninterrupted run's.
The refusals use the small oscillator system of conftest.py; the branch with a legal override
(a free input) is checked against the analytic step response of a mass on a spring.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from orchestrator import api
from orchestrator import hexplatform as hx
from orchestrator.cosim.ssp import Component, Connector, SystemDescription
from orchestrator.runner import resume_run, run_scenario
from orchestrator.scenarios import load_scenario, parse_scenario

pytestmark = pytest.mark.regression  # two of our own paths agreeing; the analytic one below
ROOT = Path(__file__).resolve().parents[2]
DURATION, EVERY = 20.0, 5.0
ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


@pytest.fixture(scope="module")
def fmus_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("ckptfmus")
    try:
        hx.build_all(d)
    except Exception as exc:  # noqa: BLE001 - the FMUs are other issues' work in progress
        pytest.skip(f"the three FMUs cannot be built: {exc}")
    return d


@pytest.fixture(scope="module")
def reference(fmus_dir, tmp_path_factory) -> Path:
    """The uninterrupted run (checkpointing too, as the interrupted ones)."""
    out = tmp_path_factory.mktemp("ref") / "ref.h5"
    scen = load_scenario("baseline-0deg", duration=DURATION)
    res = run_scenario(scen, out, system=fmus_dir / "hexplatform.ssp", checkpoint_every=EVERY)
    assert res.complete
    return out


def _timeseries(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path, "r") as f:
        return {k: f["timeseries"][k][()] for k in f["timeseries"]}


def assert_bit_identical(path: Path, reference: Path) -> None:
    a, b = _timeseries(path), _timeseries(reference)
    assert sorted(a) == sorted(b)
    assert a["time"].shape == (int(DURATION / 0.02) + 1,)
    for name in b:
        assert a[name].dtype == b[name].dtype, name
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    assert np.ptp(b["hydro.pitch"]) > 0  # the outputs move: the comparison can fail


def _start_run(fmus_dir: Path, out: Path, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "orchestrator.cli", "run", "baseline-0deg", "--fmus",
           str(fmus_dir), "--duration", str(DURATION), "--checkpoint-every", str(EVERY),
           "--out", str(out), "--no-progress", *extra]  # fmt: skip
    return subprocess.Popen(cmd, cwd=ROOT, env=ENV, stderr=subprocess.PIPE, text=True)


def _wait_for(proc: subprocess.Popen, text: str) -> str:
    """Read the run's log until ``text`` appears (the run is then stopped by the caller)."""
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if text in line:
            return "".join(seen)
    proc.wait()
    raise AssertionError(f"the run ended before {text!r}:\n{''.join(seen)[-3000:]}")


def _resume_cli(path: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "orchestrator.cli", "run", "--resume", str(path), "--no-progress",
           *extra]  # fmt: skip
    return subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=300)


def test_resume_after_sigkill_is_bit_identical(fmus_dir, reference, tmp_path):
    """SIGKILL right after the 10-s checkpoint: rows after the newest checkpoint are dropped,
    the resumed run (``hexsim run --resume``) gives every dataset bit for bit."""
    out = tmp_path / "killed.h5"
    proc = _start_run(fmus_dir, out)
    _wait_for(proc, "checkpoint at t = 10 s")
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    with h5py.File(out, "r") as f:
        assert not f.attrs["complete"]
        assert f["timeseries/time"].shape[0] < int(DURATION / 0.02) + 1
        t_ckpt = float(f["checkpoints"][str(f["checkpoints"].attrs["latest"])].attrs["time"])
    assert 10.0 <= t_ckpt < DURATION
    p = _resume_cli(out)
    assert p.returncode == 0, p.stderr[-3000:]
    assert_bit_identical(out, reference)
    meta = api.open_result(out).meta
    assert meta["complete"] is True and meta["resumed_at"] == [t_ckpt]


def test_resume_after_sigterm_is_bit_identical(fmus_dir, reference, tmp_path):
    """SIGTERM after the 5-s checkpoint: exit 143, a checkpoint at the stop time itself, and
    ``api.resume`` (the Python API) continues bit for bit."""
    out = tmp_path / "stopped.h5"
    proc = _start_run(fmus_dir, out)
    _wait_for(proc, "checkpoint at t = 5 s")
    proc.send_signal(signal.SIGTERM)
    proc.stderr.read()
    assert proc.wait(timeout=60) == 143
    meta = api.open_result(out).meta
    assert meta["complete"] is False and "SIGTERM" in meta["stop_reason"]
    t_stop = float(meta["end_time"])
    result = api.resume(out)
    assert result.complete
    assert result.meta["resumed_at"] == [t_stop]  # nothing redone: saved at the signal
    assert_bit_identical(out, reference)


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid``."""
    out = []
    for d in Path("/proc").iterdir():
        try:
            stat = (d / "stat").read_text()
        except (OSError, ValueError):
            continue
        if d.name.isdigit() and int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            out.append(int(d.name))
    return out


def test_sigterm_and_resume_with_a_worker_are_bit_identical(fmus_dir, reference, tmp_path):
    """``--workers 2``: the mooring FMU steps in a worker process (Gauss-Seidel stage [turbine,
    mooring]). SIGTERM after the 5-s checkpoint: exit 143, the worker gone with the run, the
    file readable; resumed with a worker again, every dataset equals the serial reference's."""
    out = tmp_path / "parallel.h5"
    proc = _start_run(fmus_dir, out, "--workers", "2")
    _wait_for(proc, "checkpoint at t = 5 s")
    workers = _children(proc.pid)
    assert len(workers) == 1
    proc.send_signal(signal.SIGTERM)
    proc.stderr.read()
    assert proc.wait(timeout=60) == 143
    assert not any(Path(f"/proc/{pid}").exists() for pid in workers)
    meta = api.open_result(out).meta
    assert meta["complete"] is False and "SIGTERM" in meta["stop_reason"]
    p = _resume_cli(out, "--workers", "2")
    assert p.returncode == 0, p.stderr[-3000:]
    assert_bit_identical(out, reference)


def test_branch_without_overrides_continues_the_parent_exactly(reference, tmp_path):
    """A branch from the parent's 15-s checkpoint without overrides is bit-identical to the
    parent; one from its newest checkpoint (the end, 20 s) extended by 2 s goes on to 22 s."""
    parent = tmp_path / "parent.h5"
    parent.write_bytes(reference.read_bytes())
    with h5py.File(parent, "a") as f:  # keep only the 15-s checkpoint: a branch point mid-run
        root = f["checkpoints"]
        for n in list(root):
            if float(root[n].attrs["time"]) != 15.0:
                del root[n]
    branch = api.branch(parent, out=tmp_path / "branch.h5")
    assert branch.complete and branch.meta["branch_time"] == 15.0
    assert_bit_identical(branch.path, reference)
    longer = api.branch(reference, out=tmp_path / "longer.h5", duration=2.0)
    t = _timeseries(longer.path)["time"]
    assert longer.complete and t[-1] == pytest.approx(DURATION + 2.0) and t.size == 1101


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"hydro.wave_height": 4.0}, "a fixed parameter: FMI 2.0 allows no change"),
        ({"hydro.aero_Fx": 1.0}, "an input driven by a connection"),
        ({"hydro.no_such": 1.0}, "no such variable"),
    ],
)
def test_branch_refuses_what_cannot_change_after_initialisation(reference, tmp_path, override,
                                                                 message):  # fmt: skip
    with pytest.raises(HexsimInputError, match=message):
        api.branch(reference, override, out=tmp_path / "b.h5", duration=1.0)


# -- the small oscillator system: refusals and a branch with a legal override -----------------
OSC_TOML = """
name = "osc"
duration = 2.0
step = 0.01
algorithm = "jacobi"
"""


def _stopped_osc(osc_ssp, path: Path, stop_at: float = 1.0, every: float | None = 0.25) -> Path:
    """A run of the oscillators stopped (Ctrl-C) at ``stop_at``."""

    def progress(t: float) -> None:
        if t >= stop_at:
            raise KeyboardInterrupt("test stop")

    with pytest.raises(KeyboardInterrupt):
        run_scenario(parse_scenario(OSC_TOML), path, system=osc_ssp, progress=progress,
                     checkpoint_every=every)  # fmt: skip
    return path


def test_resume_refuses_a_file_without_checkpoint(osc_ssp, tmp_path):
    path = _stopped_osc(osc_ssp, tmp_path / "r.h5", every=None)
    with pytest.raises(HexsimInputError, match="has no checkpoint to continue from"):
        api.resume(path)


def test_cli_resume_refusals(osc_ssp, tmp_path, capsys):
    from orchestrator.cli import main

    path = _stopped_osc(osc_ssp, tmp_path / "r.h5", every=None)
    assert main(["run", "--resume", str(path)]) == 2
    assert "has no checkpoint to continue from" in capsys.readouterr().err
    assert main(["run", "--resume", str(path), "--out", "x.h5"]) == 2
    assert "--out: cannot change on --resume" in capsys.readouterr().err
    assert main(["run", "--resume", str(tmp_path / "none.h5")]) == 2
    assert "no such result file" in capsys.readouterr().err


def test_resume_refuses_a_complete_run(reference):
    with pytest.raises(HexsimInputError, match="is a complete run: nothing to continue"):
        api.resume(reference)


def test_resume_refuses_another_scenario(osc_ssp, tmp_path):
    path = _stopped_osc(osc_ssp, tmp_path / "r.h5")
    other = parse_scenario(OSC_TOML + '[parameters]\n"mass1.k" = 2.0\n')
    with pytest.raises(HexsimInputError, match=r"mass1\.k: 2\.0 here, not set in the run"):
        resume_run(path, scenario=other)
    longer = parse_scenario(OSC_TOML.replace("2.0", "3.0"))
    with pytest.raises(HexsimInputError, match="stop_time: 3.0 here, 2.0 in the run"):
        resume_run(path, scenario=longer)
    assert resume_run(path, scenario=parse_scenario(OSC_TOML)).complete  # the same one is fine


def test_resume_refuses_other_fmus(osc_ssp, tmp_path):
    path = _stopped_osc(osc_ssp, tmp_path / "r.h5")
    with h5py.File(path, "a") as f:  # the run was made with another build of mass2
        guids = dict(api.open_result(path).meta["fmu_guids"], mass2="{another-guid}")
        import json

        f.attrs["fmu_guids"] = json.dumps(guids)
    with pytest.raises(HexsimInputError, match=r"FMU 'mass2': GUID .* is not the run's"):
        api.resume(path)


def test_checkpoint_refuses_an_fmu_without_serialisable_state(tmp_path):
    """The C counter FMU declares no canGetAndSetFMUstate / canSerializeFMUstate."""
    from tests.orchestrator.typed_fmus import build_counter

    fmu = build_counter(tmp_path / "counter.fmu")
    count = Connector("count", "output", "Integer")
    comp = Component("counter", "resources/counter.fmu", [count], {})
    comp.fmu_path = fmu
    desc = SystemDescription("one", [comp], [], step_size=0.01)
    scen = parse_scenario('name = "c"\nduration = 0.1\nstep = 0.01\n[output]\n'
                          'variables = ["counter.count"]\n')  # fmt: skip
    with pytest.raises(HexsimInputError, match=r"FMU 'counter' \(counter.fmu\): does not declare"):
        run_scenario(scen, tmp_path / "c.h5", system=desc, checkpoint_every=0.05)
    assert run_scenario(scen, tmp_path / "c.h5", system=desc).complete  # fine without


def test_checkpoint_every_must_be_whole_steps(osc_ssp, tmp_path):
    with pytest.raises(HexsimInputError, match="--checkpoint-every: must be a whole number"):
        run_scenario(parse_scenario(OSC_TOML), tmp_path / "r.h5", system=osc_ssp,
                     checkpoint_every=0.015)  # fmt: skip


def _free_mass(test_fmus) -> SystemDescription:
    """One mass on a spring (m = k = 1, x0 = 1), its force input F connected to nothing."""
    comp = Component("mass", "resources/mass.fmu",
                     [Connector("F", "input"), Connector("x", "output"), Connector("v", "output")],
                     {"x0": ("Real", 1.0)})  # fmt: skip
    comp.fmu_path = test_fmus["mass"]
    return SystemDescription("free-mass", [comp], [], step_size=0.001)


@pytest.mark.independent
def test_branch_sets_a_free_input_at_the_branch_point(test_fmus, tmp_path):
    """Guarantee: a branch restores the saved state, then sets the overrides (here the free
    input F = 2 N from t_b = 1 s); checked against the analytic response of m x'' + k x = F
    from the saved (x, v) at t_b: x = F/k + (x_b - F/k) cos(w t') + v_b/w sin(w t')."""
    desc = _free_mass(test_fmus)
    scen = parse_scenario('name = "m"\nduration = 1.0\nstep = 0.001\nalgorithm = "jacobi"\n')
    parent = tmp_path / "warm.h5"
    assert run_scenario(scen, parent, system=desc, checkpoint_every=1.0).complete
    res = api.branch(parent, {"mass.F": 2.0}, out=tmp_path / "b.h5", duration=6.3, system=desc)
    df = res.df
    before = df.loc[df.index <= 1.0, "mass.x"].to_numpy()
    np.testing.assert_allclose(before, np.cos(df.index[df.index <= 1.0]), atol=2e-3)
    xb, vb = df.loc[1.0, "mass.x"], df.loc[1.0, "mass.v"]
    after = df[df.index > 1.0]
    tp = after.index.to_numpy() - 1.0
    analytic = 2.0 + (xb - 2.0) * np.cos(tp) + vb * np.sin(tp)
    assert np.abs(after["mass.x"].to_numpy() - analytic).max() < 5e-3  # symplectic Euler, h 1 ms
    assert math.isclose(after["mass.x"].max(), 2.0 + math.hypot(xb - 2.0, vb), rel_tol=2e-3)
    with pytest.raises(HexsimInputError, match="mass.c: a fixed parameter"):
        api.branch(parent, {"mass.c": 0.1}, out=tmp_path / "c.h5", duration=1.0, system=desc)


def test_a_checkpoint_left_half_written_is_ignored_and_only_the_newest_are_kept(tmp_path):
    """A kill while writing leaves a group without ``complete``: the newest complete one is
    read, and the next write removes the broken one and all but the newest ``keep``."""
    from orchestrator import checkpoints

    def ckpt(t):
        return checkpoints.Checkpoint(t, int(t), int(t) + 1, {"time": t}, {"a": bytes([1, 2, 3])})

    path = tmp_path / "c.h5"
    with h5py.File(path, "w") as f:
        checkpoints.write(f, ckpt(1.0), keep=2)
        checkpoints.write(f, ckpt(2.0), keep=2)
        f["checkpoints"].create_group("2")  # half written (the next number): no 'complete'
    got = checkpoints.read_latest(path)
    assert (got.time, got.n_rows, got.fmu_states) == (2.0, 3, {"a": b"\x01\x02\x03"})
    with h5py.File(path, "a") as f:
        checkpoints.write(f, ckpt(3.0), keep=2)
        assert sorted(f["checkpoints"]) == ["1", "2"]  # 0 dropped (keep 2), the broken 2 replaced
    assert checkpoints.read_latest(path).time == 3.0
