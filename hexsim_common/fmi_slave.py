"""Base class for hexsim's pythonfmu slaves: units in the model description, errors as FMI status.

pythonfmu 0.7 writes no ``unit`` attributes, so :class:`HexsimSlave` records a unit per variable
and adds it (with ``<UnitDefinitions>``) in :meth:`to_xml`. Outputs default to
``initial="exact"`` so ``fmpy validate`` needs no ``<InitialUnknowns>``. Subclasses implement
:meth:`step`, and optionally :meth:`initialize`, :meth:`get_state` and :meth:`set_state`; any
exception there is logged with its message and turned into an FMI error status — the host lives.
"""

from __future__ import annotations

import copy
import operator
import traceback
from typing import Any
from xml.etree.ElementTree import Element, SubElement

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

_KINDS = {"real": Real, "integer": Integer, "boolean": Boolean, "string": String}
_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}


class HexsimSlave(Fmi2Slave):
    """pythonfmu slave with units, declared variables, and exception-safe stepping."""

    author = "hexsim"
    license = "Apache-2.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._units: dict[str, str] = {}
        self._initialized = False
        self._real_attr: dict[int, str] = {}  # value reference -> attribute, Real variables
        self._real_getters: dict[tuple[int, ...], Any] = {}
        self._real_settable: dict[int, str] = {}  # the same, without constants
        self._real_setters: dict[tuple[int, ...], list[str]] = {}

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
        setattr(self, name, start)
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
        var = _KINDS[kind](name, **kw)
        self.register_variable(var)
        if kind == "real":
            self._real_attr[var.value_reference] = name
            if variability != "constant":
                self._real_settable[var.value_reference] = name
        if unit:
            self._units[name] = unit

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

    # -- fast Real access (pythonfmu's get_real/set_real look up one getter lambda per value) -----
    def get_real(self, vrs: list[int]) -> list[float]:
        key = tuple(vrs)
        getter = self._real_getters.get(key)
        if getter is None:
            if not key or any(vr not in self._real_attr for vr in key):
                return super().get_real(vrs)  # pythonfmu's checks and messages
            names = [self._real_attr[vr] for vr in key]
            getter = operator.attrgetter(*names)
            if len(names) == 1:
                one = getter
                getter = lambda obj: (one(obj),)  # noqa: E731 - attrgetter of 1 is a scalar
            self._real_getters[key] = getter
        return list(map(float, getter(self)))

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        key = tuple(vrs)
        names = self._real_setters.get(key)
        if names is None:
            if any(vr not in self._real_settable for vr in key):
                return super().set_real(vrs, values)  # pythonfmu's checks and messages
            names = self._real_setters[key] = [self._real_settable[vr] for vr in key]
        if len(values) != len(names):
            return super().set_real(vrs, values)
        for name, value in zip(names, values, strict=True):
            setattr(self, name, value)

    # -- hooks for subclasses -------------------------------------------------------------------
    def initialize(self) -> None:
        """Called once on leaving initialisation mode, with parameters and inputs set."""

    def step(self, t: float, dt: float) -> None:
        """Advance from t to t + dt. Raise HexsimInputError for bad inputs."""
        raise NotImplementedError

    def get_state(self) -> dict[str, Any]:
        """Internal state beyond the FMU variables (for fmi2GetFMUstate)."""
        return {}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`get_state` returned."""

    # -- FMI plumbing ---------------------------------------------------------------------------
    def _fail(self, where: str, exc: BaseException) -> bool:
        if isinstance(exc, HexsimInputError):
            msg = f"{where}: bad input: {exc}"
        else:
            tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)[-3:])
            msg = f"{where}: {type(exc).__name__}: {exc}\n{tb}"
        self.log(msg, Fmi2Status.error)
        self.last_error = msg
        return False

    def exit_initialization_mode(self):
        try:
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

    def _get_fmu_state(self) -> dict[str, Any]:
        state = super()._get_fmu_state()
        state["__hexsim__"] = copy.deepcopy(self.get_state())
        return state

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        state = dict(state)
        inner = state.pop("__hexsim__", {})
        super()._set_fmu_state(state)
        self.set_state(copy.deepcopy(inner))
