"""The MoorDyn mooring: same frames as ours, static loads as MoorPy's, a working FMU."""

import numpy as np
import pytest

moordyn = pytest.importorskip("moordyn")

from fmpy import simulate_fmu  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from hexsim_common.frames import rotation_matrix  # noqa: E402
from mooring_fmu.build import build_moordyn_fmu  # noqa: E402
from mooring_fmu.lines import MooringSystem  # noqa: E402
from mooring_fmu.moordyn_model import MoorDynMooring  # noqa: E402
from mooring_fmu.moordyn_slave import default_spec  # noqa: E402

POSE = np.array([12.0, -6.0, 1.5, 0.06, -0.09, 0.25])


@pytest.fixture(scope="module")
def held(hex_spec):
    """MoorDyn started at POSE and held there for 1 s."""
    md = MoorDynMooring(hex_spec, pose=POSE)
    for k in range(50):
        md.step(POSE, np.zeros(6), 0.02 * k, 0.02)
    yield md
    md.close()


def test_fairleads_where_our_rotation_puts_them(held, hex_spec):
    R = rotation_matrix(*POSE[3:])
    for i, r_body in enumerate(hex_spec.fairleads()):
        p = np.array(moordyn.GetPointPos(moordyn.GetPoint(held.system, 2 * i + 2)))
        np.testing.assert_allclose(p, R @ r_body + POSE[:3], atol=1e-6)


def test_static_loads_match_moorpy(held, hex_spec):
    ref, tens = MooringSystem(hex_spec).solve(POSE)
    got = held.loads
    # lumped-mass (20 segments) vs analytic catenary: within 0.5 % of the magnitudes
    assert np.abs(got[:3] - ref[:3]).max() <= 5e-3 * np.linalg.norm(ref[:3])
    assert np.abs(got[3:] - ref[3:]).max() <= 5e-3 * np.linalg.norm(ref[3:])
    # MoorDyn's fairlead tension is taken half a segment below the fairlead: within 2 %
    np.testing.assert_allclose(held.tensions(), tens, rtol=0.02)


def test_surge_cycle_dissipates_energy(hex_spec):
    """Line drag makes the load lag the motion: over a surge cycle the mooring takes energy."""
    amp, period, dt = 4.0, 20.0, 0.02
    md = MoorDynMooring(hex_spec)
    work = 0.0
    n = int(period / dt)
    for k in range(n):
        t = k * dt
        x = amp * np.sin(2 * np.pi * t / period)
        v = amp * 2 * np.pi / period * np.cos(2 * np.pi * t / period)
        f = md.step([x, 0, 0, 0, 0, 0], [v, 0, 0, 0, 0, 0], t, dt)
        work += f[0] * v * dt
    md.close()
    assert work < 0.0, work


def test_default_spec_is_the_calibrated_hexagon(hex_spec):
    assert default_spec().diameter_scale == pytest.approx(hex_spec.diameter_scale, rel=1e-9)


@pytest.fixture(scope="module")
def md_fmu(tmp_path_factory):
    return str(build_moordyn_fmu(tmp_path_factory.mktemp("mdfmu") / "mooring_moordyn.fmu"))


def _inputs(t, **signals):
    names = ["time", "x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz"]
    arr = np.zeros(len(t), dtype=[(n, float) for n in names])
    arr["time"] = t
    for k, v in signals.items():
        arr[k] = v
    return arr


def test_moordyn_fmu_validates_and_holds_the_calibrated_pull(md_fmu):
    assert validate_fmu(md_fmu) == []
    r = simulate_fmu(
        md_fmu,
        stop_time=1.0,
        output_interval=0.02,
        input=_inputs([0.0, 1.0]),
        logger=lambda *a: None,
        debug_logging=True,
    )
    assert r["time"][-1] == pytest.approx(1.0)
    assert r["Fz"][-1] == pytest.approx(-1.05e6, rel=0.01)
    assert np.all(r["tension1"] > 0) and not r["out_of_table"].any()


def test_moordyn_fmu_nan_pose_is_logged(md_fmu):
    from fmpy.fmi1 import FMICallException

    messages = []
    with pytest.raises(FMICallException, match="fmi2DoStep failed with status 3"):
        simulate_fmu(
            md_fmu,
            stop_time=1.0,
            output_interval=0.02,
            input=_inputs([0.0, 0.5, 0.51, 1.0], yaw=[0.0, 0.0, np.nan, np.nan]),
            logger=lambda *a: messages.append(a[-1].decode()),
        )
    assert any("yaw: must be finite" in m for m in messages), messages
