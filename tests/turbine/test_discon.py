"""ROSCO's compiled DISCON via avrSWAP against the built-in controller (needs ``rosco``'s
libdiscon.so: ``pip install --no-deps rosco``; skipped without it)."""

import math
from pathlib import Path

import numpy as np
import pytest

from turbine_fmu.discon import DisconController, rosco_library
from turbine_fmu.spec import TurbineSpec
from turbine_fmu.turbine import Turbine, WindSetup

LIB = rosco_library()
pytestmark = pytest.mark.skipif(LIB is None, reason="rosco (libdiscon.so) not installed")
DT = 0.02
OM_RATED = 12.1 * math.pi / 30


def _infile() -> Path:
    """ROSCO's NREL 5 MW DISCON.IN, shipped as test data (Apache-2.0, see its README.md)."""
    return Path(__file__).resolve().parents[1] / "data/rosco_nrel5mw/DISCON.IN"


def _run(tables, controller, steps, duration):
    tb = Turbine(tables, wind=WindSetup(kind=3, steps=steps), controller=controller)
    rec = []
    for _ in range(int(duration / DT)):
        tb.step(DT)
        rec.append((tb.t, tb.rotor_speed, tb.pitch, tb.power_elec))
    return np.array(rec)


def test_discon_and_builtin_agree_on_wind_steps(tables):
    steps = [(0.0, 10.0), (100.0, 14.0), (250.0, 18.0)]
    a = _run(tables, None, steps, 400.0)
    b = _run(tables, DisconController(LIB, _infile(), TurbineSpec()), steps, 400.0)
    for t_end in (99.0, 249.0, 399.0):
        i = int(round(t_end / DT)) - 1
        # same plant, same operating point: rotor speed within 3 %, power within 2 %, pitch 0.5 deg
        assert b[i, 1] == pytest.approx(a[i, 1], rel=0.03), t_end
        assert b[i, 3] == pytest.approx(a[i, 3], rel=0.02), t_end
        assert math.degrees(abs(b[i, 2] - a[i, 2])) < 0.5, t_end
    # both keep the rotor speed bounded through the steps (the built-in's default pitch loop is
    # tuned for the floating platform, 0.2 rad/s against ROSCO's land-based 0.6: measured 1.20x)
    assert a[:, 1].max() < 1.22 * OM_RATED and b[:, 1].max() < 1.15 * OM_RATED


def test_each_instance_has_its_own_library_state(tables):
    """Two ROSCO instances stepped in turns give what each gives alone."""
    alone = []
    for v in (9.0, 16.0):
        alone.append(_run(tables, DisconController(LIB, _infile(), TurbineSpec()), [(0, v)], 20.0))
    t1 = Turbine(tables, wind=WindSetup(speed=9.0),
                 controller=DisconController(LIB, _infile(), TurbineSpec()))  # fmt: skip
    t2 = Turbine(tables, wind=WindSetup(speed=16.0),
                 controller=DisconController(LIB, _infile(), TurbineSpec()))  # fmt: skip
    r1, r2 = [], []
    for _ in range(int(20.0 / DT)):
        t1.step(DT)
        t2.step(DT)
        r1.append(t1.pitch)
        r2.append(t2.pitch)
    np.testing.assert_allclose(r1, alone[0][:, 2], atol=1e-7)
    np.testing.assert_allclose(r2, alone[1][:, 2], atol=1e-7)


def test_missing_library_is_an_input_error(tmp_path):
    from hexsim_common.errors import HexsimInputError

    with pytest.raises(HexsimInputError, match="discon_library"):
        DisconController(tmp_path / "nope.so", _infile(), TurbineSpec())
    (tmp_path / "bad.so").write_bytes(b"not a library")
    with pytest.raises(HexsimInputError, match="discon_library"):
        DisconController(tmp_path / "bad.so", _infile(), TurbineSpec())
