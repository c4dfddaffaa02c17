"""Base class for hexsim's pythonfmu slaves: units, a Real value store, errors as FMI status.

pythonfmu 0.7 writes no ``unit`` attributes, so :class:`HexsimSlave` records a unit per variable
and adds it (with ``<UnitDefinitions>``) in :meth:`to_xml`. Outputs default to
``initial="exact"`` so ``fmpy validate`` needs no ``<InitialUnknowns>``. Subclasses implement
:meth:`step`, and optionally :meth:`initialize`, :meth:`get_state` and :meth:`set_state`; any
exception there is logged with its message and turned into an FMI error status — the host lives.

Real variables live in one value store, an ``array('d')`` indexed by value reference: the
attribute ``self.x`` of a declared Real is a descriptor over its slot, :attr:`real_values` is a
numpy view of the whole store (for a slave's vectorised reads and writes, by value-reference
arrays from :meth:`value_references`), and hexsim's FMI runtime (``fmi_runtime/``) copies
``fmi2GetReal``/``fmi2SetReal`` values straight between the caller's array and the store, in C.
The ``_fmi_*`` methods are that runtime's entry points (one Python call per FMI call).

Every FMU of hexsim needs numpy and scipy; both are imported here, when the runtime imports the
slave at ``fmi2Instantiate``, so that both BLAS libraries are loaded before the runtime limits them
to one thread. Loaded later (scipy's at the first set-up), one would compute that set-up with the
host's thread count, and a state restored in a new process would no longer continue bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
import pickle
import struct
import traceback
from array import array
from collections.abc import Callable, Iterable, Sequence
from operator import itemgetter
from typing import Any, TypeVar
from xml.etree.ElementTree import Element, SubElement

import numpy as np
import scipy.linalg  # noqa: F401 - loads scipy's own BLAS now, at instantiation (see below)
from pythonfmu import (
    Boolean,
    Fmi2Causality,
    Fmi2Initial,
    Fmi2Slave,
    Fmi2Variability,
    Integer,
    Real,
    String,
)
from pythonfmu.enums import Fmi2Status

from hexsim_common.errors import HexsimInputError
from hexsim_common.signals import Signal

STATE_FORMAT = 1  # version of the pickled state of _fmi_get_state
_KINDS = {"real": Real, "integer": Integer, "boolean": Boolean, "string": String}
_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}
# FMI type of a parameter dataclass field, by its annotation
_FIELD_KINDS = {"float": "real", "int": "integer", "bool": "boolean", "str": "string"}
P = TypeVar("P")


class _RealSlot:
    """Class attribute of a declared Real: reads and writes its slot of the value store."""

    __slots__ = ("vr", "name")

    def __init__(self, vr: int, name: str):
        self.vr, self.name = vr, name

    def __get__(self, obj, cls=None):
        return self if obj is None else obj._real[self.vr]

    def __set__(self, obj, value) -> None:
        obj._real[self.vr] = value


def _fmi_kind(var) -> str:
    """One letter per value reference for the C runtime (see fmi_runtime/hexsim_fmi2.c)."""
    if isinstance(var, Real):
        if var.variability == Fmi2Variability.constant:
            return "r"
        if var.causality == Fmi2Causality.input or (
            var.causality == Fmi2Causality.parameter
            and var.variability == Fmi2Variability.tunable
        ):
            return "i"  # settable at any time
        if var.causality == Fmi2Causality.parameter:
            return "p"  # settable until fmi2ExitInitializationMode
        return "r"  # output or local: read only
    return {Integer: "I", Boolean: "B", String: "S"}.get(type(var), "?")


class HexsimSlave(Fmi2Slave):
    """pythonfmu slave with units, a Real value store, and exception-safe stepping."""

    author = "hexsim"
    license = "Apache-2.0"

    def __init__(self, **kwargs):
        self._real = array("d")  # the Real value store, by value reference
        self._rv = None  # numpy view of it (real_values)
        self._fmi_logger = None  # set by the FMI runtime: logger(status, category, message)
        super().__init__(**kwargs)
        self._units: dict[str, str] = {}
        self._initialized = False

    # -- variables ------------------------------------------------------------------------------
    def declare(
        self,
        name: str,
        causality: str,
        start: Any,
        unit: str = "",
        description: str = "",
        kind: str = "real",
        variability: str | None = None,
    ) -> None:
        """Declare an FMU variable backed by the attribute ``name`` (set to ``start``).

        causality: parameter | input | output | local. Parameters are ``fixed`` unless
        ``variability="tunable"``; outputs are ``initial="exact"``.
        """
        caus = _CAUSALITY[causality]
        kw: dict[str, Any] = {"causality": caus, "description": description or name}
        if causality == "parameter":
            kw["variability"] = (
                Fmi2Variability.tunable if variability == "tunable" else Fmi2Variability.fixed
            )
        elif variability is not None:
            kw["variability"] = getattr(Fmi2Variability, variability)
        if causality == "output":
            kw["initial"] = Fmi2Initial.exact
        if kind == "real":
            self._real_slot(len(self.vars), name)
        setattr(self, name, start)
        self.register_variable(_KINDS[kind](name, **kw))
        if unit:
            self._units[name] = unit

    def declare_signals(self, signals: Iterable[Signal], causality: str) -> None:
        """Declare interface signals (``hexsim_common.signals``) as Real inputs or outputs."""
        for s in signals:
            self.declare(s.name, causality, 0.0, s.unit, s.description)

    def declare_parameters(self, params: type) -> None:
        """Declare every field of the parameter dataclass ``params`` (fields made with
        ``hexsim_common.signals.param``) as an FMU parameter, its default the start value."""
        for f in dataclasses.fields(params):
            kind = _FIELD_KINDS[f.type if isinstance(f.type, str) else f.type.__name__]
            meta = f.metadata
            self.declare(f.name, "parameter", f.default, meta.get("unit", ""),
                         meta.get("description", ""), kind=kind,
                         variability="tunable" if meta.get("tunable") else None)  # fmt: skip

    def read_parameters(self, params: type[P]) -> P:
        """An instance of the parameter dataclass ``params`` with the variables' values."""
        values = {}
        for f in dataclasses.fields(params):
            kind = _FIELD_KINDS[f.type if isinstance(f.type, str) else f.type.__name__]
            v = getattr(self, f.name)
            values[f.name] = {"real": float, "integer": int, "boolean": bool, "string": str}[
                kind](v)
        return params(**values)

    def _real_slot(self, vr: int, name: str) -> None:
        if "." in name:
            raise ValueError(f"Real variable {name!r}: nested names are not supported")
        cls = type(self)
        slot = cls.__dict__.get(name)
        if isinstance(slot, _RealSlot):
            if slot.vr != vr:
                raise ValueError(f"{cls.__name__}.{name}: declared at value reference {vr}, "
                                 f"an earlier instance had {slot.vr}")  # fmt: skip
        else:
            setattr(cls, name, _RealSlot(vr, name))
        if len(self._real) <= vr:
            self._real.extend([math.nan] * (vr + 1 - len(self._real)))

    @property
    def real_values(self):
        """numpy float64 view of the Real value store (index: value reference; writes are the
        variables' values). Take it after the last declaration: it locks the store's size."""
        if self._rv is None:
            self._rv = np.frombuffer(self._real, dtype=np.float64)
        return self._rv

    def value_references(self, names: Sequence[str]):
        """The value references of Real variables ``names`` (numpy intp array)."""
        slots = [type(self).__dict__.get(n) for n in names]
        bad = [n for n, s in zip(names, slots, strict=True) if not isinstance(s, _RealSlot)]
        if bad:
            raise KeyError(f"not declared Real variables: {bad}")
        return np.array([s.vr for s in slots], dtype=np.intp)

    def real_block(self, names: Sequence[str]):
        """numpy view of the store over Real variables ``names`` declared one after another
        (reads see the current values, writes set them); a slave's vectorised inputs/outputs."""
        vr = self.value_references(names)
        if len(vr) and not (vr == vr[0] + np.arange(len(vr))).all():
            raise ValueError(f"not consecutive value references: {names}")
        return self.real_values[vr[0] : vr[0] + len(vr)] if len(vr) else self.real_values[:0]

    def real_writer(self, names: Sequence[str]) -> Callable[[Sequence[float]], None]:
        """``write(values)``: sets Real variables ``names`` to ``values`` (in that order) in the
        store with one ``struct.pack_into`` when their value references are a block (in any
        order: the values are permuted by one ``itemgetter``), else by numpy indexing; a
        slave's outputs published without a numpy conversion per step."""
        vr = self.value_references(names).tolist()
        self.real_values  # noqa: B018 - locks the store's size: the writer keeps it
        lo = min(vr, default=0)
        if sorted(vr) != list(range(lo, lo + len(vr))):
            rv, idx = self.real_values, np.array(vr, dtype=np.intp)

            def write(values: Sequence[float]) -> None:
                rv[idx] = values

            return write
        pack_into, store, offset = struct.Struct(f"{len(vr)}d").pack_into, self._real, 8 * lo
        if vr == sorted(vr):

            def write(values: Sequence[float]) -> None:
                pack_into(store, offset, *values)

            return write
        in_order = itemgetter(*[vr.index(r) for r in range(lo, lo + len(vr))])

        def write(values: Sequence[float]) -> None:
            pack_into(store, offset, *in_order(values))

        return write

    def to_xml(self, model_options: dict[str, str] | None = None) -> Element:
        root = super().to_xml(model_options or {})
        if self._units:
            units = Element("UnitDefinitions")
            for u in sorted(set(self._units.values())):
                SubElement(units, "Unit", attrib={"name": u})
            idx = [i for i, el in enumerate(root) if el.tag == "CoSimulation"][0]
            root.insert(idx + 1, units)
            for sv in root.find("ModelVariables"):
                u = self._units.get(sv.get("name"))
                if u is not None:
                    real = sv.find("Real")
                    if real is not None:
                        real.set("unit", u)
        return root

    # -- pythonfmu's Real access, on the store --------------------------------------------------
    def _real_var(self, vr: int, setting: bool = False) -> Real:
        var = self.vars.get(vr)
        if not isinstance(var, Real):
            raise TypeError(f"Variable with valueReference={vr} is not of type Real!")
        if setting and _fmi_kind(var) == "r":
            raise TypeError(f"Variable {var.name} (valueReference={vr}) cannot be set")
        return var

    def get_real(self, vrs: list[int]) -> list[float]:
        for vr in vrs:
            self._real_var(vr)
        return [self._real[vr] for vr in vrs]

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        for vr in vrs:
            self._real_var(vr, setting=True)
        for vr, value in zip(vrs, values, strict=True):
            self._real[vr] = value

    # -- hooks for subclasses -------------------------------------------------------------------
    def initialize(self) -> None:
        """Called once on leaving initialisation mode, with parameters and inputs set."""

    def step(self, t: float, dt: float) -> None:
        """Advance from t to t + dt. Raise HexsimInputError for bad inputs."""
        raise NotImplementedError

    def get_state(self) -> dict[str, Any]:
        """Internal state beyond the FMU variables (for fmi2GetFMUstate); picklable."""
        return {}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`get_state` returned."""

    # -- FMI plumbing ---------------------------------------------------------------------------
    def log(self, msg: str, status: Fmi2Status = Fmi2Status.ok, category: str | None = None,
            debug=None) -> None:  # fmt: skip
        """Log through the FMU's logger callback (pythonfmu's queue outside the runtime)."""
        if self._fmi_logger is None:
            return super().log(msg, status, category)
        if category is None:
            category = f"logStatus{status.name.capitalize()}"
            if category not in self.log_categories:
                category = "logAll"
        self._fmi_logger(int(status), category, str(msg))

    def _fail(self, where: str, exc: BaseException) -> bool:
        if isinstance(exc, HexsimInputError):
            msg = f"{where}: bad input: {exc}"
        else:
            tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)[-3:])
            msg = f"{where}: {type(exc).__name__}: {exc}\n{tb}"
        self.log(msg, Fmi2Status.error)
        self.last_error = msg
        return False

    def _check_parameters(self) -> None:
        for vr, var in self.vars.items():
            if isinstance(var, Real) and var.causality == Fmi2Causality.parameter:
                if math.isnan(self._real[vr]):
                    raise HexsimInputError(var.name, "must be finite, got nan")

    def exit_initialization_mode(self) -> bool:
        try:
            self._check_parameters()
            self.initialize()
            self._initialized = True
        except Exception as exc:  # noqa: BLE001 - every error becomes an FMI status
            return self._fail("initialisation", exc)
        return True

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            if not self._initialized:
                raise RuntimeError("do_step called before initialisation succeeded")
            self.step(current_time, step_size)
        except Exception as exc:  # noqa: BLE001 - every error becomes an FMI status
            return self._fail(f"t={current_time:.6g} s", exc)
        return True

    # -- entry points of hexsim's FMI runtime (fmi_runtime/hexsim_fmi2.c) -----------------------
    def _fmi_bind(self, logger) -> tuple[array, int, bytes, tuple[str, ...]]:
        """(store, its address, a kind letter per value reference, the variables' names)."""
        for vr, var in self.vars.items():
            if isinstance(var, Real) and not isinstance(type(self).__dict__.get(var.name),
                                                        _RealSlot):  # fmt: skip
                value = var.getter()  # registered by hand: move it into the store
                self.__dict__.pop(var.name, None)
                self._real_slot(vr, var.name)
                self._real[vr] = value
        if list(self.vars) != list(range(len(self.vars))):
            raise ValueError("value references must be 0..n-1")
        if len(self._real) < len(self.vars):
            self._real.extend([math.nan] * (len(self.vars) - len(self._real)))
        self.real_values  # noqa: B018 - locks the store's size: the runtime keeps its address
        self._fmi_logger = logger
        kinds = "".join(_fmi_kind(v) for v in self.vars.values()).encode("ascii")
        names = tuple(v.name for v in self.vars.values())
        return self._real, self._real.buffer_info()[0], kinds, names

    def _fmi_unbind(self) -> None:
        self._fmi_logger = None

    def _fmi_setup_experiment(self, start: float, stop: float) -> None:
        self.setup_experiment(start, None if math.isnan(stop) else stop, None)

    def _fmi_var(self, vr: int, kind: type, setting: bool):
        var = self.vars.get(vr)
        if not isinstance(var, kind):
            raise TypeError(f"value reference {vr} is not a {kind.__name__}")
        if setting:
            fixed = var.variability in (Fmi2Variability.fixed, Fmi2Variability.constant)
            if var.causality not in (Fmi2Causality.parameter, Fmi2Causality.input) or (
                var.variability == Fmi2Variability.constant
            ):
                raise TypeError(f"{var.name!r} (value reference {vr}) cannot be set")
            if fixed and self._initialized:
                raise TypeError(f"{var.name!r} (value reference {vr}) is a fixed parameter: "
                                "set it before fmi2ExitInitializationMode")  # fmt: skip
        return var

    def _fmi_get_integer(self, vrs: memoryview, out: memoryview) -> None:
        out = out.cast("i")
        for k, vr in enumerate(vrs.cast("I")):
            out[k] = int(self._fmi_var(vr, Integer, False).getter())

    def _fmi_set_integer(self, vrs: memoryview, values: memoryview) -> None:
        pairs = list(zip(vrs.cast("I"), values.cast("i"), strict=True))
        for vr, _ in pairs:
            self._fmi_var(vr, Integer, True)
        for vr, value in pairs:
            setattr(self, self.vars[vr].name, value)

    def _fmi_get_boolean(self, vrs: memoryview, out: memoryview) -> None:
        out = out.cast("i")
        for k, vr in enumerate(vrs.cast("I")):
            out[k] = 1 if self._fmi_var(vr, Boolean, False).getter() else 0

    def _fmi_set_boolean(self, vrs: memoryview, values: memoryview) -> None:
        pairs = list(zip(vrs.cast("I"), values.cast("i"), strict=True))
        for vr, _ in pairs:
            self._fmi_var(vr, Boolean, True)
        for vr, value in pairs:
            setattr(self, self.vars[vr].name, bool(value))

    def _fmi_get_string(self, vrs: memoryview) -> tuple[str, ...]:
        return tuple(str(self._fmi_var(vr, String, False).getter()) for vr in vrs.cast("I"))

    def _fmi_set_string(self, vrs: memoryview, values: tuple[str, ...]) -> None:
        pairs = list(zip(vrs.cast("I"), values, strict=True))
        for vr, _ in pairs:
            self._fmi_var(vr, String, True)
        for vr, value in pairs:
            setattr(self, self.vars[vr].name, value)

    def _fmi_get_state(self) -> bytes:
        """The whole state, pickled: every variable's value, the model's state, the mode."""
        values = {v.name: v.getter() for v in self.vars.values()}
        state = {"format": STATE_FORMAT, "class": type(self).__qualname__, "values": values,
                 "initialized": self._initialized, "model": self.get_state()}  # fmt: skip
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    def _fmi_set_state(self, blob: bytes) -> bool:
        """Restore :meth:`_fmi_get_state`'s bytes (also into a fresh instance: then the model is
        initialised from the state's parameters first). Returns whether it is initialised."""
        state = pickle.loads(blob)
        if not isinstance(state, dict) or state.get("format") != STATE_FORMAT:
            raise ValueError("not a state of this FMU (unknown format)")
        if state["class"] != type(self).__qualname__:
            raise ValueError(f"a state of {state['class']}, not of {type(self).__qualname__}")
        by_name = {v.name: v for v in self.vars.values()}
        values = state["values"]
        if set(values) != set(by_name):
            raise ValueError("the state's variables differ from this FMU's")

        def restore() -> None:
            for name, value in values.items():
                var = by_name[name]
                if isinstance(var, Real):
                    self._real[var.value_reference] = value
                else:
                    setattr(self, name, value)

        restore()
        if state["initialized"] and not self._initialized:
            self.initialize()
            self._initialized = True
        if state["initialized"]:
            self.set_state(state["model"])
        restore()  # outputs exactly as they were
        return self._initialized
