"""HexsimSlave's Real access agrees with pythonfmu's own get_real/set_real and keeps its checks."""

import numpy as np
import pytest
from pythonfmu import Fmi2Slave, Integer
from pythonfmu.enums import Fmi2Causality

from hexsim_common.fmi_slave import HexsimSlave


class _Slave(HexsimSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare("a", "parameter", 2.0, "s")
        self.declare("b", "input", 0.5, "m")
        self.declare("c", "output", np.float64(3.25), "N")
        self.declare("k", "local", 1.0, variability="constant")
        self.n = 7
        self.register_variable(Integer("n", causality=Fmi2Causality.local))


def _slave() -> _Slave:
    return _Slave(instance_name="t", resources="", visible=False, logger=None)


def _vr(s: _Slave, name: str) -> int:
    return next(v.value_reference for v in s.vars.values() if v.name == name)


def test_get_real_matches_pythonfmu():
    s = _slave()
    vrs = [_vr(s, n) for n in ("c", "a", "b", "c", "k")]
    assert s.get_real(vrs) == Fmi2Slave.get_real(s, vrs) == [3.25, 2.0, 0.5, 3.25, 1.0]
    assert all(type(x) is float for x in s.get_real(vrs))
    s.c = 9.5  # values are read at call time, not cached with the lookup
    assert s.get_real(vrs)[0] == 9.5
    assert s.get_real([_vr(s, "b")]) == [0.5]


def test_set_real_matches_pythonfmu():
    s, ref = _slave(), _slave()
    vrs = [_vr(s, "b"), _vr(s, "a")]
    s.set_real(vrs, [1.5, 4.0])
    Fmi2Slave.set_real(ref, vrs, [1.5, 4.0])
    assert (s.a, s.b) == (ref.a, ref.b) == (4.0, 1.5)


def test_wrong_type_and_constant_refused_as_pythonfmu_does():
    s = _slave()
    with pytest.raises(TypeError, match="not of type Real"):
        s.get_real([_vr(s, "a"), _vr(s, "n")])
    with pytest.raises(TypeError, match="not of type Real"):
        s.set_real([_vr(s, "n")], [1.0])
    with pytest.raises(TypeError):  # a constant has no setter in pythonfmu
        s.set_real([_vr(s, "k")], [2.0])
    assert s.k == 1.0


def test_value_store_views_are_the_attributes():
    s = _slave()
    block = s.real_block(["a", "b", "c"])  # declared one after another
    block[:] = [7.0, 8.0, 9.0]
    assert (s.a, s.b, s.c) == (7.0, 8.0, 9.0)
    s.b = -1.5
    assert block[1] == -1.5 and s.real_values[_vr(s, "b")] == -1.5
    with pytest.raises(ValueError, match="not consecutive"):
        s.real_block(["a", "c"])
    with pytest.raises(KeyError):
        s.value_references(["n"])  # an Integer


@pytest.mark.regression
def test_real_writer_sets_the_named_variables_in_any_order():
    """One struct.pack_into over a block of value references (in order or permuted), numpy
    indexing for scattered ones: each writes exactly the named variables, as setattr would."""
    for names, values in ((["a", "b", "c"], [7.0, 8.0, 9.0]), (["c", "a", "b"], [1.0, 2.0, 3]),
                          (["c", "a"], [-4.0, 5.5])):  # fmt: skip
        s, ref = _slave(), _slave()
        s.real_writer(names)(values)
        for n, v in zip(names, values, strict=True):
            setattr(ref, n, float(v))
        assert [(s.a, s.b, s.c, s.k)] == [(ref.a, ref.b, ref.c, ref.k)]
        assert all(type(getattr(s, n)) is float for n in names)
    with pytest.raises(KeyError):
        _slave().real_writer(["a", "n"])  # an Integer


def test_runtime_kinds_say_what_may_be_set_when():
    s = _slave()
    store, address, kinds, names = s._fmi_bind(logger=None)
    assert address == store.buffer_info()[0] and len(kinds) == len(names) == len(s.vars)
    kind = dict(zip(names, kinds.decode(), strict=True))
    assert kind == {"a": "p", "b": "i", "c": "r", "k": "r", "n": "I"}


def test_state_pickle_restores_every_value_and_refuses_another_class():
    s = _slave()
    s.b, s.n = 4.25, 11
    blob = s._fmi_get_state()
    s.b, s.n = 0.0, 0
    assert s._fmi_set_state(blob) is False  # not initialised
    assert (s.b, s.n) == (4.25, 11)

    class _Other(_Slave):
        pass

    with pytest.raises(ValueError, match="a state of _Slave"):
        _Other(instance_name="o", resources="", visible=False, logger=None)._fmi_set_state(blob)
