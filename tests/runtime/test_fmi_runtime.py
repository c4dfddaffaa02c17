"""hexsim's FMI runtime in other tools: honest errors, fmpy validate, FMU state get/set/serialise.

The FMUs come from conftest.py (built once per session). Rollback: state at t1, step to t2, set the
state, step to t2 again -> the same outputs bit for bit; the serialised state continued in a new
process -> bit for bit the uninterrupted run.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.runtime.fmi_run import CASES, MESSAGES, H, Run

ROOT = Path(__file__).resolve().parents[2]
N1, N2 = 100, 100  # steps to t1 = 2 s, then on to t2 = 4 s (the slow test: 100 s and 200 s)


BAD = [
    ("turbine", "wind_speed", "-3", "wind_speed: must be >= 0, got -3.0"),
    ("hydro", "wave_height", "nan", "wave_height: must be finite, got nan"),
    ("hydro", "database_file", "/no/such/db.h5", "database_file: hydro database not found"),
]


def _fmpy_cli() -> list[str]:
    exe = shutil.which("fmpy")
    return [exe] if exe else [sys.executable, "-c", "from fmpy.cli import main; main()"]


@pytest.mark.parametrize(("name", "var", "value", "message"), BAD)
def test_fmpy_cli_bad_parameter_exits_non_zero_with_the_message(
    fmus, tmp_path, name, var, value, message
):
    cmd = [*_fmpy_cli(), "simulate", str(fmus[name]), "--start-values", var, value,
           "--stop-time", "1", "--output-file", str(tmp_path / "out.csv")]  # fmt: skip
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert p.returncode != 0
    assert message in p.stdout + p.stderr
    assert "fmi2ExitInitializationMode failed with status 3" in p.stderr


@pytest.mark.parametrize(("name", "var", "value", "message"), BAD)
def test_simulate_fmu_bad_parameter_raises(fmus, name, var, value, message):
    from fmpy import simulate_fmu
    from fmpy.fmi1 import FMICallException

    messages = []
    start = {var: value if var.endswith("_file") else float(value)}
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode"):
        simulate_fmu(str(fmus[name]), stop_time=1.0, output_interval=H, start_values=start,
                     logger=lambda *a: messages.append(a[-1].decode()))  # fmt: skip
    assert any(message in m for m in messages), messages


@pytest.mark.parametrize("name", ["hydro", "turbine", "mooring"])
def test_fmpy_validate_passes(fmus, name):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[name])) == []


@pytest.mark.parametrize("name", ["hydro", "turbine", "mooring"])
def test_state_declared_in_model_description(fmus, name):
    from fmpy import read_model_description

    cs = read_model_description(str(fmus[name])).coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate


def rollback_and_serialise(fmu: Path, name: str, n1: int, n2: int, tmp: Path) -> None:
    """The two checks of the module docstring for one FMU."""
    run = Run(fmu, CASES[name])
    run.step(n1)
    t1 = run.t
    state = run.fmu.getFMUState()
    blob = bytes(run.fmu.serializeFMUState(state))
    first = run.step(n2)
    assert np.ptp(first, axis=0).max() > 0  # the outputs move: the check can fail
    run.fmu.setFMUState(state)
    run.t = t1
    again = run.step(n2)
    run.fmu.freeFMUState(state)
    run.close()
    np.testing.assert_array_equal(again, first)  # bit for bit

    (tmp / "state.bin").write_bytes(blob)
    out = tmp / "continued.npy"
    cmd = [sys.executable, "-m", "tests.runtime.fmi_run", name, str(fmu), str(tmp / "state.bin"),
           repr(t1), str(n2), str(out)]  # fmt: skip
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    np.testing.assert_array_equal(np.load(out), first)


@pytest.mark.parametrize("name", ["hydro", "turbine", "mooring"])
def test_rollback_and_serialised_state_are_bit_identical(fmus, name, tmp_path):
    rollback_and_serialise(fmus[name], name, N1, N2, tmp_path)


def test_moordyn_rollback_and_serialised_state_are_bit_identical(tmp_path):
    pytest.importorskip("moordyn")
    from mooring_fmu.build import build_moordyn_fmu

    fmu = build_moordyn_fmu(tmp_path / "mooring_moordyn.fmu")
    rollback_and_serialise(fmu, "mooring_moordyn", 25, 25, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hydro", "turbine", "mooring"])
def test_rollback_at_100_s_to_200_s(fmus, name, tmp_path):
    n = int(round(100.0 / H))
    rollback_and_serialise(fmus[name], name, n, n, tmp_path)


def test_state_of_one_fmu_is_refused_by_another(fmus):
    from fmpy.fmi1 import FMICallException

    a, b = Run(fmus["mooring"], CASES["mooring"]), Run(fmus["turbine"], CASES["turbine"])
    try:
        blob = bytes(a.fmu.serializeFMUState(a.fmu.getFMUState()))
        st = b.fmu.deserializeFMUState(blob)
        with pytest.raises(FMICallException, match="fmi2SetFMUstate"):
            b.fmu.setFMUState(st)
        assert "a state of HexsimMooring, not of HexsimTurbine" in MESSAGES[-1]
    finally:
        a.close()
        b.close()


def test_fixed_parameter_after_initialisation_is_an_error(fmus):
    from fmpy.fmi1 import FMICallException

    run = Run(fmus["turbine"], CASES["turbine"])
    try:
        with pytest.raises(FMICallException, match="fmi2SetReal"):
            run.fmu.setReal([run.vr["wind_speed"].valueReference], [5.0])
        assert "'wind_speed' (value reference" in MESSAGES[-1]
        assert "fixed parameter" in MESSAGES[-1]
        assert math.isfinite(run.fmu.getReal([run.vr["rotor_speed"].valueReference])[0])
    finally:
        run.close()


def test_one_database_and_pinned_requirements(fmus):
    import zipfile

    names = zipfile.ZipFile(fmus["hydro"]).namelist()
    assert [n for n in names if n.endswith(".h5")] == ["resources/baseline_hydro.h5"]
    for name, fmu in fmus.items():
        req = zipfile.ZipFile(fmu).read("resources/requirements.txt").decode().split()
        assert "numpy>=2" in req, (name, req)
