"""The mooring FMU: validates, runs standalone under fmpy, and fails cleanly on bad input."""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from mooring_fmu.build import build_mooring_fmu
from mooring_fmu.interp import TableInterpolator
from mooring_fmu.lines import MooringSystem
from mooring_fmu.table import load_table

POSE = ("x", "y", "z", "roll", "pitch", "yaw")


@pytest.fixture(scope="module")
def fmu(small_table_file, tmp_path_factory):
    return str(build_mooring_fmu(tmp_path_factory.mktemp("fmu") / "mooring.fmu", small_table_file))


def _inputs(t, **signals):
    names = ["time", *POSE, "vx", "vy", "vz", "wx", "wy", "wz"]
    arr = np.zeros(len(t), dtype=[(n, float) for n in names])
    arr["time"] = t
    for k, v in signals.items():
        arr[k] = v
    return arr


def _run(fmu, inp, stop=2.0, **kw):
    messages = []
    kw.setdefault("logger", lambda *a: messages.append(a[-1].decode()))
    r = simulate_fmu(
        fmu,
        stop_time=stop,
        output_interval=0.1,
        input=inp,
        debug_logging=True,
        **kw,
    )
    return r, messages


def test_validates_with_units(fmu):
    assert validate_fmu(fmu) == []
    units = {v.name: v.unit for v in read_model_description(fmu).modelVariables}
    assert units["x"] == "m" and units["yaw"] == "rad" and units["wz"] == "rad/s"
    assert units["Fx"] == "N" and units["Mz"] == "N.m" and units["tension3"] == "N"


def test_standalone_loads_follow_the_table_and_moorpy(fmu, small_table_file, hex_spec):
    small_table = load_table(small_table_file)  # as the FMU reads it (float32 storage)
    t = np.linspace(0.0, 2.0, 21)
    inp = _inputs(t, x=4.0 * t, y=-1.5 * t, z=0.5 * t, pitch=0.02 * t, yaw=-0.03 * t)
    r, _ = _run(fmu, inp)
    interp = TableInterpolator(small_table)
    ms = MooringSystem(hex_spec)
    for row in r[::5]:
        # co-simulation: the output at t + h is the load at the pose set for the step from t
        t_in = max(row["time"] - 0.1, 0.0)
        pose = [np.interp(t_in, t, inp[n]) for n in POSE]
        want, _ = interp(pose)
        got = np.array([row[n] for n in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])
        np.testing.assert_allclose(got, want[:6], rtol=1e-9, atol=1e-6)
        np.testing.assert_allclose([row[f"tension{i}"] for i in (1, 2, 3)], want[6:], rtol=1e-9)
        direct, _ = ms.solve(pose)
        assert np.abs(got[:3] - direct[:3]).max() <= 0.02 * small_table.max_force()
    assert r["Fz"][0] == pytest.approx(-1.05e6, rel=0.01)  # the calibrated pull at rest
    assert r["Fx"][-1] < -1e5  # surge +8 m: restoring
    assert not r["out_of_table"].any()


def test_outside_table_clamps_flags_and_warns_once(fmu, small_table_file):
    small_table = load_table(small_table_file)
    t = np.array([0.0, 1.0, 2.0])
    r, messages = _run(fmu, _inputs(t, x=[0.0, 30.0, 60.0]))
    assert r["time"][-1] == pytest.approx(2.0)
    assert r["out_of_table"][-1] == 1 and r["out_of_table"][0] == 0
    edge, _ = TableInterpolator(small_table)([10.0, 0, 0, 0, 0, 0])
    assert r["Fx"][-1] == pytest.approx(edge[0], rel=1e-9)
    assert sum("outside the mooring table" in m for m in messages) == 1


def test_linear_damping(fmu):
    t = np.array([0.0, 2.0])
    r0, _ = _run(fmu, _inputs(t, vx=[0.5, 0.5]))
    r1, _ = _run(fmu, _inputs(t, vx=[0.5, 0.5]), start_values={"damping_x": 2.0e5})
    assert r1["Fx"][-1] - r0["Fx"][-1] == pytest.approx(-1.0e5, rel=1e-9)


def test_nan_pose_is_logged_and_an_fmi_error(fmu):
    from fmpy.fmi1 import FMICallException

    t = np.array([0.0, 2.0])
    messages = []
    with pytest.raises(FMICallException, match="status 3"):  # fmi2Error; the host lives
        _run(fmu, _inputs(t, roll=[np.nan, np.nan]),
             logger=lambda *a: messages.append(a[-1].decode()))  # fmt: skip
    assert any("roll: must be finite" in m for m in messages)


@pytest.mark.parametrize("kind", ["missing", "corrupt"])
def test_missing_or_corrupt_table_is_an_fmi_error(fmu, tmp_path, kind):
    path = tmp_path / "table.h5"
    if kind == "corrupt":
        path.write_bytes(b"\x89HDF\r\n garbage")
    from fmpy.fmi1 import FMICallException

    messages = []
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode"):  # host lives
        _run(fmu, _inputs(np.array([0.0, 1.0])), stop=1.0, start_values={"table_file": str(path)},
             logger=lambda *a: messages.append(a[-1].decode()))  # fmt: skip
    assert any(m.startswith("initialisation: bad input: table_file") and str(path) in m
               for m in messages), messages  # fmt: skip


def test_default_table_fmu_runs_twice_in_one_process(tmp_path):
    """The shipped table is found in each instance's own resources (fmpy deletes the folder of
    the first run, whose bundle stays imported)."""
    fmu = str(build_mooring_fmu(tmp_path / "mooring.fmu"))
    for _ in range(2):
        r, messages = _run(fmu, _inputs(np.array([0.0, 1.0])), stop=1.0)
        assert r["time"][-1] == pytest.approx(1.0), messages
        assert r["Fz"][0] == pytest.approx(-1.05e6, rel=0.01)


def test_default_line_table_fmu_follows_moorpy_and_clamps_once(tmp_path, hex_spec):
    """The shipped line table inside the FMU: MoorPy's loads in the envelope; a fairlead beyond
    the table is clamped, flagged and warned about once."""
    fmu = str(build_mooring_fmu(tmp_path / "mooring.fmu"))
    t = np.array([0.0, 1.0, 2.0, 3.0])
    inp = _inputs(t, x=[0.0, 12.0, 300.0, 300.0], pitch=[0.0, 0.1, 0.1, 0.1])
    r, messages = _run(fmu, inp, stop=3.0)
    ms = MooringSystem(hex_spec)
    row = r[np.isclose(r["time"], 0.6)][0]  # the load at the pose set at t = 0.5
    want, _ = ms.solve([6.0, 0, 0, 0, 0.05, 0])
    got = np.array([row[n] for n in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")])
    np.testing.assert_allclose(got[:3], want[:3], atol=1e-3 * np.abs(want[:3]).max())
    np.testing.assert_allclose(got[3:], want[3:], atol=1e-3 * np.abs(want[3:]).max())
    assert r["out_of_table"][-1] == 1 and not r["out_of_table"][:8].any()
    assert sum("outside the mooring table" in m for m in messages) == 1
