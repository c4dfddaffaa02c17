"""The FMU builder: a toy FMU built like ours validates, runs under fmpy, and fails cleanly."""

from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from fmu_packaging.builder import build_fmu

TOY = Path(__file__).parent / "toy"


@pytest.fixture(scope="module")
def toy_fmu(tmp_path_factory):
    return build_fmu("toy_fmu", "toy_slave", tmp_path_factory.mktemp("fmu") / "toy.fmu", root=TOY)


def _inp(u):
    return np.array([(0.0, u), (10.0, u)], dtype=[("time", float), ("u", float)])


def test_validates_with_units(toy_fmu):
    assert validate_fmu(str(toy_fmu)) == []
    md = read_model_description(str(toy_fmu))
    units = {v.name: v.unit for v in md.modelVariables}
    assert units == {"tau": "s", "u": "m", "x": "m"}


def test_bundled_under_own_name(toy_fmu):
    import zipfile

    names = zipfile.ZipFile(toy_fmu).namelist()
    assert "resources/_hexsim_toy_fmu/lag.py" in names
    assert "resources/_hexsim_toy_fmu/_common/errors.py" in names
    assert "resources/requirements.txt" in names
    src = zipfile.ZipFile(toy_fmu).read("resources/toy_slave.py").decode()
    assert "hexsim_common" not in src.replace("_hexsim_toy_fmu._common", "")


def test_simulates_exact_lag(toy_fmu):
    r = simulate_fmu(str(toy_fmu), stop_time=4.0, output_interval=0.5, input=_inp(1.0))
    np.testing.assert_allclose(r["x"], 1 - np.exp(-r["time"] / 2.0), atol=1e-12)


def test_bad_input_is_logged_and_an_fmi_error(toy_fmu):
    from fmpy.fmi1 import FMICallException

    messages = []
    with pytest.raises(FMICallException, match="fmi2DoStep failed with status 3"):
        simulate_fmu(
            str(toy_fmu),
            stop_time=4.0,
            output_interval=0.5,
            input=_inp(np.nan),
            logger=lambda *a: messages.append(a[-1].decode()),
        )
    assert any("u: must be finite" in m for m in messages)


def test_binaries_are_hexsim_runtime_and_state_declared(toy_fmu):
    import zipfile

    from fmu_packaging.runtime import prebuilt

    z = zipfile.ZipFile(toy_fmu)
    bins = [n for n in z.namelist() if n.startswith("binaries/")]
    assert bins == ["binaries/linux64/HexsimToy.so"]
    assert z.read(bins[0]) == prebuilt()["linux64"].read_bytes()
    cs = read_model_description(str(toy_fmu)).coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate


def test_bundled_under_another_name_with_given_resources(tmp_path):
    """``bundle_as`` (how the MoorDyn mooring FMU is made): the package and every import of it
    go to the other bundle, bytes land as a resource, the packaging tool is recorded."""
    import zipfile

    from fmu_packaging import BUILT_WITH, fingerprint, recorded_fingerprint

    fmu = build_fmu("toy_fmu", "toy_slave", tmp_path / "toy2.fmu", root=TOY,
                    resources={"note.json": b'{"a": 1}'}, bundle_as="toy2_fmu")  # fmt: skip
    z = zipfile.ZipFile(fmu)
    names = z.namelist()
    assert "resources/_hexsim_toy2_fmu/lag.py" in names
    assert "resources/_hexsim_toy2_fmu/_common/errors.py" in names
    assert not any("_hexsim_toy_fmu" in n for n in names)
    assert z.read("resources/note.json") == b'{"a": 1}'
    assert z.read(f"resources/{BUILT_WITH}").decode().strip() == fingerprint()
    assert recorded_fingerprint(fmu) == fingerprint()
    slave = z.read("resources/toy_slave.py").decode()
    assert "from _hexsim_toy2_fmu.lag import" in slave and "_hexsim_toy_fmu" not in slave


def test_reserved_resource_name_is_refused(tmp_path):
    from hexsim_common.errors import HexsimInputError

    with pytest.raises(HexsimInputError, match="requirements.txt.*reserved"):
        build_fmu("toy_fmu", "toy_slave", tmp_path / "t.fmu", root=TOY,
                  resources={"requirements.txt": b"numpy"})  # fmt: skip


def _host_calls(fmu_path, tmp_path):
    """A toy FMU instance with tau = 2 s initialised, and the runtime's host calls bound to it
    (input u, output x): what orchestrator.cosim's master steps (FmuInstance._bind_calls); also
    a set_real that gathers u from signals[2] (the signal vector of 3 returned last)."""
    import ctypes

    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path), tmp_path),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="toy")  # fmt: skip
    cb = fmi2CallbackFunctions()  # its own logger: fmpy's default one may point to a freed one
    cb.logger = fmi2CallbackLoggerTYPE(lambda *a: s.messages.append(a[-1].decode()))
    s.messages = []
    s.instantiate(callbacks=cb)  # kept as s.callbacks
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    host = ctypes.PyDLL(s.dll._name, handle=s.dll._handle).hexsim_fmi2_host_calls
    p_vr, p_dbl = ctypes.POINTER(ctypes.c_uint), ctypes.POINTER(ctypes.c_double)
    host.argtypes = [ctypes.c_void_p, p_vr, ctypes.c_size_t, p_dbl, ctypes.c_void_p,
                     ctypes.c_void_p, p_vr, ctypes.c_size_t, p_dbl]  # fmt: skip
    host.restype = ctypes.py_object
    s.bufs = ((ctypes.c_uint * 1)(vr["u"]), (ctypes.c_double * 1)(), (ctypes.c_uint * 1)(vr["x"]),
              (ctypes.c_double * 1)(), (ctypes.c_double * 3)(), np.array([2], dtype=np.intp))
    calls = host(s.component, s.bufs[0], 1, s.bufs[1], None, None, s.bufs[2], 1, s.bufs[3])
    gather = host(s.component, s.bufs[0], 1, s.bufs[1], s.bufs[5].ctypes.data,
                  ctypes.addressof(s.bufs[4]), s.bufs[2], 1, s.bufs[3])  # fmt: skip
    return s, s.bufs[1], s.bufs[3], (*calls, gather[0], s.bufs[4])


@pytest.mark.independent
def test_host_calls_step_the_exact_lag(toy_fmu, tmp_path):
    """set_real, do_step, get_real of hexsim_fmi2_host_calls: x(t) = 1 - exp(-t / tau) for u = 1,
    and what fmi2GetReal through fmpy reads."""
    s, u, x, (set_real, do_step, get_real, set_gathered, signals) = _host_calls(toy_fmu, tmp_path)
    u[0] = 1.0
    got = []
    for k in range(8):
        assert set_real() == 0 and do_step(0.5 * k, 0.5) == 0 and get_real() == 0
        got.append(x[0])
    signals[2] = 0.0  # then u = 0 from the signal vector: x decays from x(4 s)
    for k in range(8, 12):
        assert set_gathered() == 0 and do_step(0.5 * k, 0.5) == 0 and get_real() == 0
        got.append(x[0])
    t = 0.5 * np.arange(1, 13)
    x4 = 1 - np.exp(-4.0 / 2.0)
    want = np.where(t <= 4.0, 1 - np.exp(-t / 2.0), x4 * np.exp(-(t - 4.0) / 2.0))
    np.testing.assert_allclose(got, want, atol=1e-12)
    vr_x = next(v.valueReference for v in read_model_description(str(toy_fmu)).modelVariables
                if v.name == "x")  # fmt: skip
    assert s.getReal([vr_x]) == [got[-1]]
    s.freeInstance()


@pytest.mark.regression
def test_host_calls_report_failures_as_status(toy_fmu, tmp_path):
    """A bad input makes do_step return fmi2Error (3) and refuse later steps; a wrong call is a
    Python TypeError, not a crash."""
    s, u, x, (set_real, do_step, get_real, *_) = _host_calls(toy_fmu, tmp_path)
    with pytest.raises(TypeError, match=r"do_step\(t, h\) takes exactly 2 arguments"):
        do_step(0.0)
    u[0] = np.nan
    assert set_real() == 0
    assert do_step(0.0, 0.5) == 3
    assert any("u: must be finite" in m for m in s.messages)
    assert do_step(0.5, 0.5) == 3  # in error after the failure
    s.freeInstance()


def test_same_package_fmus_in_one_process_each_run_their_own_code(tmp_path):
    """Two FMUs of one package (here: the toy, the second's lag with gain 2) simulated one after
    the other in one process, each unpacked into a folder FMPy deletes after its run: each runs its
    own code (the analytic lag of its gain), not the first one's modules left in sys.modules."""
    import shutil

    fmus = {}
    for gain in (1.0, 2.0):
        root = tmp_path / f"gain{gain:g}"
        shutil.copytree(TOY, root)
        lag = root / "toy_fmu" / "lag.py"
        g = f"{gain!r} * u"
        lag.write_text(lag.read_text().replace("u + (x - u)", f"{g} + (x - {g})"))
        fmus[gain] = build_fmu("toy_fmu", "toy_slave", tmp_path / f"toy{gain:g}.fmu", root=root)
    for gain in (1.0, 2.0, 1.0):
        r = simulate_fmu(str(fmus[gain]), stop_time=4.0, output_interval=0.5, input=_inp(1.0))
        np.testing.assert_allclose(r["x"], gain * (1 - np.exp(-r["time"] / 2.0)), atol=1e-12)


def test_fmu_ships_hash_checked_bytecode_of_its_sources(toy_fmu):
    """Every Python source in the FMU's resources has its bytecode beside it for the building
    Python, checked by the source's hash (so an unpacked copy imports without compiling)."""
    import importlib.util
    import sys
    import zipfile

    z = zipfile.ZipFile(toy_fmu)
    sources = [n for n in z.namelist() if n.startswith("resources/") and n.endswith(".py")]
    assert "resources/toy_slave.py" in sources
    for name in sources:
        folder, file = name.rsplit("/", 1)
        pyc = z.read(f"{folder}/__pycache__/{file[:-3]}.{sys.implementation.cache_tag}.pyc")
        assert pyc[:4] == importlib.util.MAGIC_NUMBER
        assert int.from_bytes(pyc[4:8], "little") == 0b11  # hash-based, checked
        assert pyc[8:16] == importlib.util.source_hash(z.read(name))
