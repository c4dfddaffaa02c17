"""FMUs stepping in worker processes (``workers`` >= 2): the same results as the serial master,
the same errors, and no process left behind.

The oscillators of conftest.py (Jacobi: one stage of mass1, mass2, spring; Gauss-Seidel in the
system order: [mass1, mass2], [spring], since the masses read only the spring) and the typed
system of test_typed_system.py (Integer, Boolean, String signals; an FMU that ends the run).
The real system through a worker, with a checkpoint and a resume: test_checkpoint.py.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from orchestrator.cosim import FmuError, Master, MasterSettings
from orchestrator.cosim.settings import AUTO_WORKERS_MIN_STEPS, worker_lanes
from orchestrator.cosim.ssp import read_ssp, write_ssp
from orchestrator.cosim.worker import WorkerDied

from .conftest import two_oscillators
from .test_typed_system import SCEN, typed_fmus, typed_system  # noqa: F401 - a fixture

pytestmark = pytest.mark.regression  # our serial and parallel paths agreeing


def _run(ssp, tmp_path, workers, algorithm="jacobi", stop=2.0, progress=None, **kw):
    """Rows, records, which instances were remote, and the stage names of one run."""
    desc = read_ssp(ssp, tmp_path / f"w{np.random.randint(1e9)}")
    s = MasterSettings(stop_time=stop, step=0.01, algorithm=algorithm, workers=workers, **kw)
    rows = []
    with Master(desc, s) as m:
        remote = {i.name: i.remote for i in m.instances}
        stages = m.stage_names()
        try:
            m.run(sink=lambda r: rows.append(r.copy()), progress=progress and progress(m),
                  progress_every=10)  # fmt: skip
        finally:
            pids = [w.proc.pid for w in m.workers]
    for pid in pids:  # the master ended its workers
        with pytest.raises(ChildProcessError):
            os.waitpid(pid, os.WNOHANG)
        assert not os.path.exists(f"/proc/{pid}")
    return np.array(rows), remote, stages


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_parallel_runs_are_bit_identical_to_the_serial_one(osc_ssp, tmp_path, algorithm):
    serial, remote, stages = _run(osc_ssp, tmp_path, 1, algorithm)
    assert not any(remote.values())
    if algorithm == "gauss-seidel":
        assert stages == [["mass1", "mass2"], ["spring"]]
    for workers in (2, 3):
        rows, remote, _ = _run(osc_ssp, tmp_path, workers, algorithm)
        np.testing.assert_array_equal(rows, serial)
        assert not remote["mass1"] and remote["mass2"]  # a stage's first FMU stays in the master
        assert remote["spring"] == (algorithm == "jacobi")  # alone in its Gauss-Seidel stage
    assert np.ptp(serial[:, 1]) > 0.1  # the masses move: the comparison can fail


def test_typed_signals_and_an_fmu_ending_the_run_through_a_worker(typed_fmus, tmp_path):  # noqa: F811
    from orchestrator.runner import run_scenario
    from orchestrator.scenarios import load_scenario
    from tests.orchestrator.same_results import differences

    ssp = typed_system(typed_fmus, tmp_path / "typed.ssp")
    p = tmp_path / "typed.toml"
    p.write_text(SCEN.format(ssp=ssp, algorithm="jacobi"))
    a, b = run_scenario(load_scenario(p), tmp_path / "a.h5", workers=1), None
    b = run_scenario(load_scenario(p), tmp_path / "b.h5", workers=2)
    assert a.complete and b.complete and a.n_steps == b.n_steps == 25
    assert "counter" in b.stop_reason  # counter (in the master) ended it
    problems, n = differences(str(tmp_path / "a.h5"), str(tmp_path / "b.h5"))
    assert not problems and n > 5
    # the relay (in the worker) ends the run (Jacobi: it sees count 20 one step late), then
    # fails it with its own message: as in one process
    p.write_text(SCEN.format(ssp=ssp, algorithm="jacobi") + '"relay.stop_at" = 20\n')
    c = [run_scenario(load_scenario(p), tmp_path / "c.h5", workers=w) for w in (1, 2)]
    assert c[1].complete and "'relay' ended the run at t = 0.04 s" in c[1].stop_reason
    assert c[0].stop_reason == c[1].stop_reason and c[1].n_steps == 4
    p.write_text(SCEN.format(ssp=ssp, algorithm="jacobi") + '"relay.fail_at" = 20\n')
    d = [run_scenario(load_scenario(p), tmp_path / "d.h5", workers=w) for w in (1, 2)]
    assert isinstance(d[1].error, FmuError) and "cannot go on" in str(d[1].error)
    assert str(d[0].error) == str(d[1].error)


def _osc(test_fmus, tmp_path, **params):
    desc = two_oscillators()
    for k, v in params.items():
        desc.components[1].parameters[k] = ("Real", v)
    return write_ssp(desc, tmp_path / "s.ssp", {"resources/mass.fmu": test_fmus["mass"],
                                                "resources/spring.fmu": test_fmus["spring"]})


def test_an_fmu_error_in_a_worker_is_the_serial_run_s_error(test_fmus, tmp_path, caplog,
                                                           monkeypatch):
    """mass2 (in the worker) hits its end stop at 0.5 m near t = 3.35 s; a negative mass is
    refused at initialisation: the same FmuError, message and all, as in one process, and the
    FMU's logged message in the master's log."""
    import logging

    monkeypatch.setattr(logging.getLogger("hexsim"), "propagate", True)  # main() may unset it
    ssp = _osc(test_fmus, tmp_path, x_limit=0.5)
    errors = []
    for workers in (1, 2):
        caplog.clear()
        with pytest.raises(FmuError) as e:
            _run(ssp, tmp_path, workers, stop=10.0)
        errors.append(e.value)
        logged = [r for r in caplog.records if "beyond the end stop" in r.getMessage()]
        assert logged and logged[0].name == "hexsim.master" and logged[0].levelname != "DEBUG"
    assert str(errors[0]) == str(errors[1]) and "beyond the end stop" in str(errors[1])
    assert (errors[1].component, errors[1].function) == ("mass2", "fmi2DoStep")
    assert not isinstance(errors[1], WorkerDied)
    ssp = _osc(test_fmus, tmp_path, m=-1.0)
    with pytest.raises(FmuError) as e:
        _run(ssp, tmp_path, 2, stop=1.0)
    assert e.value.component == "mass2" and e.value.function == "fmi2ExitInitializationMode"
    assert "m: must be > 0" in str(e.value)


def test_a_killed_worker_stops_the_run_naming_its_fmu(osc_ssp, tmp_path):
    def kill_at_half(master):
        def progress(t):
            if t >= 0.5 and master.workers[0].proc.poll() is None:
                os.kill(master.workers[0].proc.pid, signal.SIGKILL)

        return progress

    with pytest.raises(WorkerDied) as e:
        _run(osc_ssp, tmp_path, 2, progress=kill_at_half)
    msg = str(e.value)
    assert e.value.component == "mass2" and "killed by SIGKILL" in msg and "worker" in msg
    assert 0.5 <= e.value.time <= 0.6 and isinstance(e.value, FmuError)


def test_worker_setting_is_checked_and_auto_keeps_short_runs_serial(osc_ssp, tmp_path,
                                                                   monkeypatch):
    desc = read_ssp(osc_ssp, tmp_path)
    for bad in (-1, "two", 1.5, True):
        with pytest.raises(HexsimInputErrors) as e:
            Master(desc, MasterSettings(stop_time=1.0, step=0.01, workers=bad))
        assert "workers" in str(e.value)
    assert worker_lanes("auto", AUTO_WORKERS_MIN_STEPS - 1, 3) == 1
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1})
    for load, lanes in ((0.0, 2), (1.2, 2), (1.6, 1), (3.5, 1)):  # CPUs others leave idle
        monkeypatch.setattr(os, "getloadavg", lambda load=load: (load, load, load))
        assert worker_lanes("auto", AUTO_WORKERS_MIN_STEPS, 3) == lanes
    assert worker_lanes("auto", AUTO_WORKERS_MIN_STEPS, 3, "gauss-seidel") == 1  # unless asked
    assert worker_lanes(2, 10, 2, "gauss-seidel") == 2
    assert worker_lanes(0, 10**6, 3) == worker_lanes(1, 10**6, 3) == 1
    assert worker_lanes(8, 10, 3) == 3  # no more lanes than FMUs in the widest stage
    with Master(desc, MasterSettings(stop_time=1.0, step=0.01, workers="auto")) as m:  # 100 steps
        assert m.lanes == 1 and not m.workers
    assert MasterSettings(stop_time=1.0, step=0.01).workers == 1  # serial unless asked


def test_scenario_and_cli_take_workers(tmp_path, capsys):
    from orchestrator.cli import main
    from orchestrator.scenarios import parse_scenario

    assert parse_scenario("duration = 1.0\nstep = 0.1\nworkers = 2\n").workers == 2
    with pytest.raises(HexsimInputError, match="workers"):
        parse_scenario('duration = 1.0\nstep = 0.1\nworkers = "many"\n')
    with pytest.raises(SystemExit):
        main(["run", "still-water", "--workers", "-2"])
    assert "--workers" in capsys.readouterr().err
