"""The fixed-step FMI 2.0 co-simulation master, on FMPy's low-level API (``FMU2Slave``).

It knows the FMUs only through their ``modelDescription.xml``: the system file says which FMUs,
which outputs feed which inputs and which parameter values to bind; the scenario adds start
values. Each step (communication step ``h``) is either

- **Jacobi**: every FMU gets the others' outputs at t, all step t -> t+h, then all outputs are read;
- **Gauss-Seidel**: in a configurable order, each FMU gets the newest outputs (those of FMUs
  already stepped to t+h), steps, and its outputs are read at once.

An FMU with a step multiple ``n`` (multi-rate) does ``n`` sub-steps of ``h/n`` per communication
step, its inputs held. Signals of the four FMI 2.0 base types move (enumerations as Integer):
value references are resolved once; Real outputs are read by ``fmi2GetReal`` straight into one
preallocated vector ``y`` of every needed Real output, and each FMU's Real inputs are gathered
from it with one ``numpy.take`` into a preallocated ctypes buffer; Integer and Boolean signals
likewise in int32 vectors, String signals in a list.

An FMU may end the run itself: ``fmi2DoStep`` returning ``fmi2Discard`` with
``fmi2GetBooleanStatus(fmi2Terminated)`` true (as the Modelica Reference-FMU ``Stair`` does at its
end) stops the run normally at the last communication point, ``complete`` with a ``stop_reason``
naming the FMU and the time.

A run can be checkpointed and resumed (:mod:`orchestrator.checkpoints`): :meth:`Master.run` calls
a ``checkpoint`` hook every n steps and can start from a restored state (``resume``); the
master's own part of a checkpoint is :meth:`Master.master_state`.

Any FMI call returning a status worse than warning (an exception inside one of our pythonfmu
slaves gives ``fmi2Discard`` or ``fmi2Error`` with a logged message) stops the run with an
:class:`FmuError` naming the FMU, the time, the call and the messages the FMU logged. A NaN,
infinite or huge value (``|y| >= divergence_limit``) stops it with a :class:`DivergenceError`.
"""

from __future__ import annotations

import ctypes
import fnmatch
import shutil
import signal
import tempfile
import threading
import time as _time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hexsim_common.logs import get_logger
from orchestrator.checks import check_system
from orchestrator.safezip import check_archive
from orchestrator.ssp import SystemDescription

log = get_logger("master")

ALGORITHMS = ("jacobi", "gauss-seidel")
SIGNAL_TYPES = ("Real", "Integer", "Boolean", "String")  # FMI 2.0 base types (enum: Integer)
_FMI2_TERMINATED = 3  # fmi2StatusKind fmi2Terminated
MAX_STEPS = 10**8  # communication steps of one run
_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]


class FmuError(RuntimeError):
    """An FMU refused a call: names the FMU, the time, the FMI function and its log."""

    def __init__(self, component: str, time: float, function: str, status: int, messages):
        self.component = component
        self.time = time
        self.function = function
        self.status = status
        self.messages = list(messages)
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        said = "; ".join(m.strip() for m in self.messages) or "(nothing logged)"
        super().__init__(
            f"FMU '{component}' failed at t = {time:.6g} s: {function} returned {label}. "
            f"It logged: {said}"
        )


class FmuEndedRun(Exception):
    """An FMU asked to end the simulation (fmi2Discard + fmi2Terminated): a normal end."""

    def __init__(self, component: str, time: float):
        self.component, self.time = component, time
        super().__init__(
            f"FMU '{component}' ended the run at t = {time:.6g} s "
            "(fmi2DoStep returned fmi2Discard with fmi2Terminated true)"
        )


def signal_type(var) -> str:
    """The base type a variable's signal moves as (an enumeration is an Integer)."""
    return "Integer" if var.type == "Enumeration" else var.type


class DivergenceError(RuntimeError):
    """A recorded or connected value became NaN, infinite or larger than the limit."""

    def __init__(self, time: float, variable: str, value: float, limit: float):
        self.time, self.variable, self.value = time, variable, value
        super().__init__(
            f"diverging state at t = {time:.6g} s: {variable} = {value:g} "
            f"(NaN, infinite or |value| >= {limit:g})"
        )


@dataclass
class MasterSettings:
    """How to run: times, algorithm, order, step multiples, what to record."""

    stop_time: float
    step: float
    start_time: float = 0.0
    algorithm: str = "jacobi"
    order: Sequence[str] | None = None  # Gauss-Seidel order (default: system order)
    substeps: Mapping[str, int] = field(default_factory=dict)
    record: Sequence[str] = ("*",)  # "component.variable" names or glob patterns
    record_every: int = 1  # record one row every n communication steps
    divergence_limit: float = 1e15

    def validate(self, components: Sequence[str]) -> None:
        """Raise listing every problem of these settings for a system of ``components``."""
        errors = []
        if not (self.step > 0 and np.isfinite(self.step)):
            errors.append(HexsimInputError("step", f"must be > 0, got {self.step}"))
        elif not self.stop_time > self.start_time:
            errors.append(HexsimInputError("duration", "must be > 0"))
        else:
            n = (self.stop_time - self.start_time) / self.step
            if not n <= MAX_STEPS:
                errors.append(HexsimInputError("duration", f"{n:.3g} steps (> {MAX_STEPS})"))
            elif abs(n - round(n)) > 1e-6 * max(1.0, n):
                errors.append(
                    HexsimInputError("duration", f"must be a whole number of steps {self.step}")
                )
        if self.algorithm not in ALGORITHMS:
            errors.append(HexsimInputError("algorithm", f"must be one of {ALGORITHMS}"))
        if self.order is not None and sorted(self.order) != sorted(components):
            errors.append(HexsimInputError("order", f"must list each of {list(components)} once"))
        for name, n in self.substeps.items():
            if name not in components:
                errors.append(HexsimInputError(f"substeps.{name}", "no such component"))
            if not (isinstance(n, int) and n >= 1):
                errors.append(
                    HexsimInputError(f"substeps.{name}", f"must be an integer >= 1, got {n!r}")
                )
        if not (isinstance(self.record_every, int) and self.record_every >= 1):
            errors.append(HexsimInputError("record_every", "must be an integer >= 1"))
        if errors:
            raise HexsimInputErrors(errors, context="run settings")


@dataclass
class RunResult:
    complete: bool
    stop_reason: str
    end_time: float
    n_steps: int
    wall_time_s: float
    fmu_time_s: dict[str, float]


# fmpy's native logger proxy keeps ONE Python logger for the whole process, so every instance
# uses the same callback, which hands each message to the instance of that name
_LOG_SINKS: dict[str, Callable] = {}
_LOGGER = []


def _dispatch_logger(logger_type):
    if not _LOGGER:

        def dispatch(env, instance_name, status, category, message):
            name = instance_name.decode("utf-8", "replace") if instance_name else ""
            sink = _LOG_SINKS.get(name)
            if sink is not None:
                sink(env, instance_name, status, category, message)
            else:
                log.info("%s: %s", name, (message or b"").decode("utf-8", "replace"))

        _LOGGER.append(logger_type(dispatch))
    return _LOGGER[0]


# pythonfmu FMUs share this interpreter: a bundle imported by one instance stays in sys.modules
# with its files in that instance's unzip folder, and later instances of the same FMU use it.
# So unzip folders live as long as the process (removed at exit), one per (instance, FMU file
# content), reused by later runs of the same FMU: never deleted under a cached module.
_UNZIP: dict[str, Path] = {}
_IN_USE: set[Path] = set()


def _unzip_dir(name: str, fmu: Path, root: Path | None) -> tuple[Path, bool]:
    """A folder for instance ``name`` of ``fmu`` and whether it must be extracted."""
    import atexit
    import hashlib

    if root is None:
        if "root" not in _UNZIP:
            _UNZIP["root"] = Path(tempfile.mkdtemp(prefix="hexsim_fmus_"))
            atexit.register(shutil.rmtree, _UNZIP["root"], True)
        root = _UNZIP["root"]
    digest = hashlib.sha256(fmu.read_bytes()).hexdigest()[:16]
    n = 0
    while True:
        d = Path(root) / f"{name}-{digest}" / str(n)
        if d not in _IN_USE:
            break
        n += 1
    _IN_USE.add(d)
    _BY_CONTENT.setdefault(digest, set()).add(d)
    fresh = not (d / _EXTRACTED).is_file()
    return d, fresh


_BY_CONTENT: dict[str, set[Path]] = {}  # FMU content digest -> its unzip folders
_EXTRACTED = ".hexsim-extracted"  # written once a folder is completely extracted


def _isolate_python_modules(unzipdir: Path) -> None:
    """Before a pythonfmu FMU is instantiated: forget modules it ships that this process
    imported from a *different* FMU file (another build of the same package), so that it
    imports its own. Two builds sharing cached modules mismatch variables and can crash."""
    import sys

    res = unzipdir / "resources"
    slave = res / "slavemodule.txt"
    if not slave.is_file():
        return
    names = {slave.read_text().strip()}
    names |= {p.name for p in res.iterdir() if (p / "__init__.py").is_file()}
    names |= {p.stem for p in res.glob("*.py")}
    names.discard("pythonfmu")  # the wrapper's own package: the installed one is used
    same = [d for dirs in _BY_CONTENT.values() if unzipdir in dirs for d in dirs]
    for mod in list(sys.modules):
        if mod.split(".")[0] not in names:
            continue
        file = getattr(sys.modules[mod], "__file__", None)
        if file and not any(Path(file).is_relative_to(d) for d in same):
            del sys.modules[mod]


STOP_SIGNALS = ("SIGINT", "SIGTERM")  # Ctrl-C; what `timeout` and batch schedulers send


@contextmanager
def _deferred_signals():
    """While stepping, Ctrl-C or SIGTERM sets a flag (the signal's name) the loop checks after
    each step: a KeyboardInterrupt raised inside an FMU's own Python code (pythonfmu runs in this
    interpreter) would make that FMU fail fatally instead of stopping the run cleanly. A second
    signal stops at once."""
    flag: list[str] = []
    if threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum, frame):
        if flag:
            raise KeyboardInterrupt(f"{signal.Signals(signum).name} (second signal)")
        flag.append(signal.Signals(signum).name)

    sigs = [getattr(signal, n) for n in STOP_SIGNALS]
    old = {s: signal.signal(s, handler) for s in sigs}
    try:
        yield flag
    finally:
        for s, h in old.items():
            signal.signal(s, h)


class FmuInstance:
    """One FMU instance: unpacked in its own folder, with its log and its fast call buffers."""

    def __init__(self, name: str, fmu_path: Path, unzip_root: Path | None = None, md=None):
        from fmpy import calloc, extract, free, read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        self.name = name
        self.path = Path(fmu_path)
        self.unzipdir, fresh = _unzip_dir(name, self.path, unzip_root)
        check_archive(self.path, self.unzipdir)
        self.md = md or read_model_description(str(self.path))
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.messages: deque[str] = deque(maxlen=20)
        if fresh:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            extract(str(self.path), self.unzipdir)
            (self.unzipdir / _EXTRACTED).write_text(str(self.path))
        from fmpy import platform, sharedLibraryExtension

        lib = f"binaries/{platform}/{self.md.coSimulation.modelIdentifier}{sharedLibraryExtension}"
        if not (self.unzipdir / lib).is_file():
            raise HexsimInputError(f"{name} ({self.path})", f"the FMU has no {lib}")
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(self.unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        cb = fmi2CallbackFunctions()
        cb.logger = _dispatch_logger(fmi2CallbackLoggerTYPE)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(cb))
        except Exception:  # noqa: BLE001 - without the proxy messages are unformatted
            pass
        self._callbacks = cb
        _LOG_SINKS[name] = self._on_log
        self.instantiated = False
        self.init_time_s = 0.0
        self.worst = 0  # worst status of a logged message (pythonfmu may return OK regardless)
        self.fatal = False  # after fmi2Fatal the FMI standard allows no further call
        self.substeps = 1
        self.time_s = 0.0

    def _on_log(self, component, instance_name, status, category, message) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        self.messages.append(text)
        self.worst = max(self.worst, int(status))
        if status >= 1:
            log.warning("%s: %s", self.name, text.strip())
        else:
            log.debug("%s: %s", self.name, text.strip())

    def call(self, t: float, function: str, *args):
        """A high-level fmpy call whose failure becomes an :class:`FmuError`."""
        from fmpy.fmi1 import FMICallException

        try:
            return getattr(self.fmu, function)(*args)
        except FMICallException as exc:
            raise self.error(t, exc.function, exc.status) from None

    def error(self, t: float, function: str, status: int) -> FmuError:
        """The :class:`FmuError` of a failed call (remembering a fatal status)."""
        self.fatal = self.fatal or status >= 4
        return FmuError(self.name, t, function, status, self.messages)

    def instantiate(self, t0: float, t_stop: float) -> None:
        _isolate_python_modules(self.unzipdir)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.instantiated = True
        self.comp = self.fmu.component
        self.call(t0, "setupExperiment", None, t0, t_stop)

    def set_start_values(self, t0: float, values: Mapping[str, Any]) -> None:
        """Set parameter and input start values (before initialisation mode)."""
        groups: dict[str, tuple[list, list]] = {}
        for name, value in values.items():
            v = self.variables[name]
            vtype = "Integer" if v.type == "Enumeration" else v.type
            groups.setdefault(vtype, ([], []))
            groups[vtype][0].append(v.valueReference)
            groups[vtype][1].append(value)
        for vtype, (vrs, vals) in groups.items():
            if vtype == "Real":
                vals = [float(x) for x in vals]
            elif vtype == "Integer":
                vals = [int(x) for x in vals]
            elif vtype == "Boolean":
                vals = [bool(x) for x in vals]
            else:
                vals = [str(x) for x in vals]
            self.call(t0, f"set{vtype}", vrs, vals)

    def bind_buffers(
        self,
        inputs: Mapping[str, Sequence[str]],
        outputs: Mapping[str, Sequence[str]],
        signals: Mapping[str, Any],
        offsets: Mapping[str, int],
        sources: Mapping[str, Sequence[int]],
    ) -> None:
        """Resolve value references once, per base type. Outputs of type T land in
        ``signals[T][offsets[T]:...]``; inputs of type T are gathered from ``signals[T]`` at
        ``sources[T]``. Real signals take the fast path (``in_vr``, ``out_ptr``, ...)."""
        c_uint, c_double, c_int = ctypes.c_uint, ctypes.c_double, ctypes.c_int

        def vrs(names):
            return (c_uint * len(names))(*[self.variables[n].valueReference for n in names])

        r_in, r_out = list(inputs.get("Real", ())), list(outputs.get("Real", ()))
        self.n_in, self.n_out = len(r_in), len(r_out)
        self.in_vr = vrs(r_in)
        self.in_buf = (c_double * self.n_in)()
        self.u = np.ctypeslib.as_array(self.in_buf) if self.n_in else np.empty(0)
        self.src = np.asarray(sources.get("Real", ()), dtype=np.intp)
        self.out_vr = vrs(r_out)
        y = signals["Real"]
        self.out_ptr = ctypes.cast(
            y.ctypes.data + 8 * offsets.get("Real", 0), ctypes.POINTER(c_double)
        )
        dll = self.fmu.dll
        self.f_set, self.f_get, self.f_step = dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep
        # Integer, Boolean (fmi2Boolean is a C int) and String signals
        self.typed_in, self.typed_out = [], []
        for vtype in SIGNAL_TYPES[1:]:
            names_in, names_out = list(inputs.get(vtype, ())), list(outputs.get(vtype, ()))
            if names_in:
                src = np.asarray(sources[vtype], dtype=np.intp)
                if vtype == "String":
                    vr = [self.variables[n].valueReference for n in names_in]
                    self.typed_in.append((vtype, vr, None, src, None))
                else:
                    buf = (c_int * len(names_in))()
                    u = np.ctypeslib.as_array(buf)
                    self.typed_in.append((vtype, vrs(names_in), buf, src, u))
            if names_out:
                off = offsets[vtype]
                if vtype == "String":
                    vr = [self.variables[n].valueReference for n in names_out]
                    self.typed_out.append((vtype, vr, len(names_out), off, None))
                else:
                    arr = signals[vtype]
                    ptr = ctypes.cast(arr.ctypes.data + 4 * off, ctypes.POINTER(c_int))
                    self.typed_out.append((vtype, vrs(names_out), len(names_out), off, ptr))

    def get_typed(self, t: float, signals: Mapping[str, Any]) -> None:
        """Read the Integer, Boolean and String outputs into ``signals``."""
        for vtype, vr, n, off, ptr in self.typed_out:
            if ptr is None:
                try:
                    values = self.fmu.getString(vr)
                except Exception:  # noqa: BLE001 - fmpy raises on a non-OK status
                    raise self.error(t, "fmi2GetString", 3) from None
                signals["String"][off : off + n] = [
                    v.decode("utf-8", "replace") if v is not None else "" for v in values
                ]
            else:
                st = getattr(self.fmu.dll, f"fmi2Get{vtype}")(self.comp, vr, n, ptr)
                if st > 1:
                    raise self.error(t, f"fmi2Get{vtype}", st)

    def set_typed(self, t: float, signals: Mapping[str, Any]) -> None:
        """Give the Integer, Boolean and String inputs their sources' values."""
        for vtype, vr, buf, src, u in self.typed_in:
            if buf is None:
                strings = signals["String"]
                try:
                    self.fmu.setString(vr, [strings[i] for i in src])
                except Exception:  # noqa: BLE001
                    raise self.error(t, "fmi2SetString", 3) from None
            else:
                np.take(signals[vtype], src, out=u)
                st = getattr(self.fmu.dll, f"fmi2Set{vtype}")(self.comp, vr, len(src), buf)
                if st > 1:
                    raise self.error(t, f"fmi2Set{vtype}", st)

    def asked_to_stop(self) -> bool:
        """After fmi2Discard from fmi2DoStep: did the FMU say it terminated (fmi2Terminated)
        without logging an error? (Not an FMU that fails and cannot say so.)"""
        if self.worst >= 3:
            return False
        value = ctypes.c_int(0)
        said, worst = list(self.messages), self.worst
        try:
            st = self.fmu.dll.fmi2GetBooleanStatus(
                self.comp, _FMI2_TERMINATED, ctypes.byref(value)
            )
        except Exception:  # noqa: BLE001 - an FMU without the function
            return False
        if st != 0:  # e.g. pythonfmu: "not supported"; keep the step's own messages
            self.messages.clear()
            self.messages.extend(said)
            self.worst = worst
            return False
        return bool(value.value) and self.worst < 3

    def can_serialize(self) -> bool:
        """Whether the model description declares fmi2Get/SetFMUstate and their serialisation."""
        cs = self.md.coSimulation
        return bool(cs.canGetAndSetFMUstate and cs.canSerializeFMUstate)

    def serialized_state(self, t: float) -> bytes:
        """``fmi2GetFMUstate`` + ``fmi2SerializeFMUstate``: the FMU's whole state as bytes."""
        state = self.call(t, "getFMUState")
        try:
            return bytes(self.call(t, "serializeFMUState", state))
        finally:
            self.call(t, "freeFMUState", state)

    def restore_state(self, t: float, blob: bytes) -> None:
        """``fmi2DeSerializeFMUstate`` + ``fmi2SetFMUstate`` of :meth:`serialized_state`'s bytes."""
        state = self.call(t, "deserializeFMUState", blob)
        try:
            self.call(t, "setFMUState", state)
        finally:
            self.call(t, "freeFMUState", state)

    def free(self) -> None:
        if self.instantiated and not self.fatal:
            try:
                self.fmu.terminate()
            except Exception:  # noqa: BLE001 - a failed FMU may refuse to terminate
                pass
            try:
                # not fmpy's freeInstance(), which also dlcloses the library: the instance is
                # freed, the library stays loaded while its folder is in use (pythonfmu's
                # library is NODELETE anyway, through its STB_GNU_UNIQUE symbols).
                self.fmu.fmi2FreeInstance(self.fmu.component)
            except Exception:  # noqa: BLE001
                pass
            self.instantiated = False
        if _LOG_SINKS.get(self.name) == self._on_log:
            del _LOG_SINKS[self.name]
        _IN_USE.discard(self.unzipdir)


def resolve_records(patterns: Sequence[str], instances: Sequence[FmuInstance]) -> list[str]:
    """Full names ``component.variable`` of the outputs/locals (of any base type) matched by
    ``patterns``.

    A pattern without a dot is applied to every component (``"x"`` = every component's ``x``).
    Exact names that match nothing are an error, and so is a lone pattern that matches nothing;
    among several patterns, each that matches nothing is a warning.
    """
    candidates = []
    for inst in instances:
        for v in inst.md.modelVariables:
            if v.causality in ("output", "local") and signal_type(v) in SIGNAL_TYPES:
                candidates.append(f"{inst.name}.{v.name}")
    out, errors = [], []
    for pat in patterns:
        full = pat if "." in pat else f"*.{pat}"
        hits = [c for c in candidates if fnmatch.fnmatchcase(c, full)]
        if not hits:
            if not any(ch in pat for ch in "*?["):
                errors.append(
                    HexsimInputError(f"output {pat}", "no output or local of that name")
                )
            elif len(patterns) == 1:
                errors.append(HexsimInputError(f"output {pat}", "pattern matches no output"))
            else:
                log.warning("output pattern %r matches no output", pat)
        out.extend(h for h in hits if h not in out)
    if patterns and not out and not errors:
        errors.append(HexsimInputError(f"output {list(patterns)}", "no pattern matches anything"))
    if errors:
        raise HexsimInputErrors(errors, context="outputs to record")
    return out


class Master:
    """Load the FMUs of a system, check it, initialise, and step it to the end."""

    def __init__(
        self,
        system: SystemDescription,
        settings: MasterSettings,
        start_values: Mapping[str, Mapping[str, Any]] | None = None,
        workdir: str | Path | None = None,
    ):
        from fmpy import read_model_description

        self.system = system
        self.settings = settings
        names = [c.name for c in system.components]
        settings.validate(names)
        self.start_values = {k: dict(v) for k, v in (start_values or {}).items()}
        unknown = [k for k in self.start_values if k not in names]
        if unknown:
            raise HexsimInputErrors(
                [HexsimInputError(k, "no such component in the system") for k in unknown],
                context="start values",
            )
        mds = {}
        for c in system.components:
            check_archive(c.fmu_path)
            mds[c.name] = read_model_description(str(c.fmu_path))
        self.notes = check_system(system, mds, self.start_values)
        for note in self.notes:
            log.info("check: %s", note)
        self._own_workdir = workdir is None
        self.workdir = Path(workdir or tempfile.mkdtemp(prefix="hexsim_run_"))
        self.instances: list[FmuInstance] = []
        try:
            for c in system.components:
                inst = FmuInstance(c.name, c.fmu_path, None, mds[c.name])
                inst.substeps = int(settings.substeps.get(c.name, 1))
                self.instances.append(inst)
            self.records = resolve_records(settings.record, self.instances)
            self._layout()
        except BaseException:
            self.close()
            raise

    # -- layout of the signal vector ------------------------------------------------------------
    def _layout(self) -> None:
        by_name = {i.name: i for i in self.instances}
        outputs: dict[str, list[str]] = {i.name: [] for i in self.instances}
        for con in self.system.connections:
            if con.start_connector not in outputs[con.start_element]:
                outputs[con.start_element].append(con.start_connector)
        for full in self.records:
            comp, var = full.split(".", 1)
            if var not in outputs[comp]:
                outputs[comp].append(var)
        # one signal vector per base type; index: full name -> (type, position)
        self.index: dict[str, tuple[str, int]] = {}
        count = dict.fromkeys(SIGNAL_TYPES, 0)
        offsets: dict[str, dict[str, int]] = {}
        typed_out: dict[str, dict[str, list[str]]] = {}
        for inst in self.instances:
            offsets[inst.name] = dict(count)
            typed_out[inst.name] = {t: [] for t in SIGNAL_TYPES}
            for var in outputs[inst.name]:
                vtype = signal_type(inst.variables[var])
                typed_out[inst.name][vtype].append(var)
            for vtype in SIGNAL_TYPES:
                for var in typed_out[inst.name][vtype]:
                    self.index[f"{inst.name}.{var}"] = (vtype, count[vtype])
                    count[vtype] += 1
        self.y = np.zeros(count["Real"])
        self.signals: dict[str, Any] = {
            "Real": self.y,
            "Integer": np.zeros(count["Integer"], dtype=np.int32),
            "Boolean": np.zeros(count["Boolean"], dtype=np.int32),
            "String": [""] * count["String"],
        }
        self._abs = np.zeros(count["Real"])
        self.names = [n for n, (t, _) in self.index.items() if t == "Real"]  # order of y
        for inst in self.instances:
            cons = [c for c in self.system.connections if c.end_element == inst.name]
            inputs: dict[str, list[str]] = {t: [] for t in SIGNAL_TYPES}
            sources: dict[str, list[int]] = {t: [] for t in SIGNAL_TYPES}
            for c in cons:
                vtype, k = self.index[c.start]
                inputs[vtype].append(c.end_connector)
                sources[vtype].append(k)
            inst.bind_buffers(inputs, typed_out[inst.name], self.signals, offsets[inst.name],
                              sources)  # fmt: skip
        # recorded: Real, Integer, Boolean as columns of the float64 row (exact for int32 and
        # bool), in that order; String separately
        by_type = {t: [r for r in self.records if self.index[r][0] == t] for t in SIGNAL_TYPES}
        self.records = [r for t in SIGNAL_TYPES for r in by_type[t]]
        self.record_types = {r: self.index[r][0] for r in self.records}
        self.rec_idx = np.array([self.index[r][1] for r in by_type["Real"]], dtype=np.intp)
        self._rec_typed = [
            (t, np.array([self.index[r][1] for r in by_type[t]], dtype=np.intp))
            for t in ("Integer", "Boolean")
            if by_type[t]
        ]
        self._rec_str = [self.index[r][1] for r in by_type["String"]]
        self._typed = any(i.typed_in or i.typed_out for i in self.instances)
        order = self.settings.order or [i.name for i in self.instances]
        self.order = [by_name[n] for n in order]

    def _fill_row(self, row: np.ndarray, t: float) -> list[str] | None:
        """[t, Real..., Integer..., Boolean...] records into ``row``; the String ones returned."""
        row[0] = t
        n = 1 + self.rec_idx.size
        np.take(self.y, self.rec_idx, out=row[1:n])
        for vtype, idx in self._rec_typed:
            row[n : n + idx.size] = self.signals[vtype][idx]
            n += idx.size
        if self._rec_str:
            strings = self.signals["String"]
            return [strings[i] for i in self._rec_str]
        return None

    def _record_attr(self, attr: str) -> dict[str, str]:
        """One model-description attribute of each recorded variable ("" where missing)."""
        by_name = {i.name: i for i in self.instances}
        out = {}
        for full in self.records:
            comp, var = full.split(".", 1)
            out[full] = getattr(by_name[comp].variables[var], attr) or ""
        return out

    def units(self) -> dict[str, str]:
        """Unit of each recorded variable (from the model descriptions)."""
        return self._record_attr("unit")

    def descriptions(self) -> dict[str, str]:
        """Description of each recorded variable (from the model descriptions)."""
        return self._record_attr("description")

    def guids(self) -> dict[str, str]:
        return {i.name: i.md.guid for i in self.instances}

    # -- the run --------------------------------------------------------------------------------
    def _get(self, inst: FmuInstance, t: float) -> None:
        if inst.n_out:
            st = inst.f_get(inst.comp, inst.out_vr, inst.n_out, inst.out_ptr)
            if st > 1:
                raise inst.error(t, "fmi2GetReal", st)
        if inst.typed_out:
            inst.get_typed(t, self.signals)

    def _set(self, inst: FmuInstance, t: float) -> None:
        if inst.n_in:
            np.take(self.y, inst.src, out=inst.u)
            st = inst.f_set(inst.comp, inst.in_vr, inst.n_in, inst.in_buf)
            if st > 1:
                raise inst.error(t, "fmi2SetReal", st)
        if inst.typed_in:
            inst.set_typed(t, self.signals)

    def _step_failed(self, inst: FmuInstance, t: float, status: int) -> Exception:
        """The exception for a non-OK fmi2DoStep: the FMU's request to stop, or its error."""
        if status == 2 and inst.asked_to_stop():
            return FmuEndedRun(inst.name, t)
        return inst.error(t, "fmi2DoStep", status)

    def initialize(self) -> None:
        """Instantiate, set start values, and go through initialisation mode (in order)."""
        s = self.settings
        t0 = s.start_time
        clock = _time.perf_counter
        for inst in self.instances:
            c0 = clock()
            inst.instantiate(t0, s.stop_time)
            values = {k: v for k, (_, v) in self.system.component(inst.name).parameters.items()}
            values.update(self.start_values.get(inst.name, {}))
            inst.set_start_values(t0, values)
            inst.call(t0, "enterInitializationMode")
            self._get(inst, t0)  # start outputs, so that inputs have sensible values
            inst.init_time_s = clock() - c0
        for inst in self.order:
            c0 = clock()
            self._set(inst, t0)
            inst.worst = 0
            inst.call(t0, "exitInitializationMode")
            if inst.worst >= 3:  # pythonfmu ignores a failed exit_initialization_mode
                raise inst.error(t0, "fmi2ExitInitializationMode", inst.worst)
            self._get(inst, t0)
            inst.init_time_s += clock() - c0
        self._check_finite(t0)

    def _check_finite(self, t: float) -> None:
        if self.y.size == 0:
            return
        np.abs(self.y, out=self._abs)
        if not self._abs.max() < self.settings.divergence_limit:
            bad = int(np.argmax(~(self._abs < self.settings.divergence_limit)))
            raise DivergenceError(
                t, self.names[bad], float(self.y[bad]), self.settings.divergence_limit
            )

    def run(
        self,
        sink: Callable[[np.ndarray], None] | None = None,
        progress: Callable[[float], None] | None = None,
        progress_every: int = 50,
        checkpoint: Callable[[Master], None] | None = None,
        checkpoint_every: int = 0,
        resume: Callable[[Master], None] | None = None,
    ) -> RunResult:
        """Initialise and step to the end; ``sink(row)`` gets [t, recorded...] rows (numeric
        records as float64: Real, then Integer, then Boolean), ``sink(row, strings)`` when String
        variables are recorded too. An FMU that ends the run itself ends it normally
        (``stop_reason`` says which and when).

        ``checkpoint(master)`` is called every ``checkpoint_every`` communication steps (the
        end included: a branch point) and on Ctrl-C/SIGTERM before stopping; ``resume(master)``,
        called after initialisation instead of recording the first row, restores a checkpoint
        (FMU states and :meth:`set_master_state`): the loop goes on from its ``steps_done``.

        Errors (FmuError, DivergenceError, KeyboardInterrupt -- also for SIGTERM) propagate after
        ``self.end_time`` and ``self.steps_done`` are updated, so the caller can close its file.
        """
        self.steps_done = 0
        self.end_time = self.settings.start_time
        wall0 = self._wall0 = _time.perf_counter()
        reason = ""
        with _deferred_signals() as interrupted:
            try:
                self._loop(sink, progress, progress_every, interrupted,
                           checkpoint, checkpoint_every, resume)  # fmt: skip
            except FmuEndedRun as ended:  # a normal end, at the last communication point
                reason = str(ended)
                log.info("%s", reason)
        self.wall_time_s = _time.perf_counter() - wall0
        return RunResult(
            True, reason, self.end_time, self.steps_done, self.wall_time_s, self.fmu_times()
        )

    def _loop(self, sink, progress, progress_every, interrupted, checkpoint=None,
              checkpoint_every=0, resume=None) -> None:  # fmt: skip
        s = self.settings
        t0, h = s.start_time, s.step
        n_steps = int(round((s.stop_time - t0) / h))
        n_num = sum(1 for r in self.records if self.record_types[r] != "String")
        row = np.empty(1 + n_num)
        rec = row[1:]
        y, rec_idx, take = self.y, self.rec_idx, np.take
        fast_rows = not self._rec_typed and not self._rec_str
        every = s.record_every
        c_init = _time.perf_counter()
        self.initialize()
        k0 = 0
        if resume is not None:
            resume(self)
            k0 = self.steps_done
        self.init_time_s = _time.perf_counter() - c_init
        if sink is not None and resume is None:
            strings = self._fill_row(row, t0)
            sink(row) if strings is None else sink(row, strings)
        gauss_seidel = s.algorithm == "gauss-seidel"
        insts = self.order if gauss_seidel else self.instances
        subs = [(inst, inst.substeps, h / inst.substeps) for inst in insts]
        clock = _time.perf_counter
        for k in range(k0, n_steps):
            t = t0 + k * h
            if gauss_seidel:
                for inst, m, hs in subs:
                    c0 = clock()
                    self._set(inst, t)
                    for j in range(m):
                        st = inst.f_step(inst.comp, t + j * hs, hs, 1)
                        if st > 1:
                            raise self._step_failed(inst, t + j * hs, st)
                    self._get(inst, t + h)
                    inst.time_s += clock() - c0
            else:
                for inst, m, hs in subs:
                    c0 = clock()
                    self._set(inst, t)
                    for j in range(m):
                        st = inst.f_step(inst.comp, t + j * hs, hs, 1)
                        if st > 1:
                            raise self._step_failed(inst, t + j * hs, st)
                    inst.time_s += clock() - c0
                for inst, _, _ in subs:
                    c0 = clock()
                    self._get(inst, t + h)
                    inst.time_s += clock() - c0
            t1 = t0 + (k + 1) * h
            self._check_finite(t1)
            self.steps_done = k + 1
            self.end_time = t1
            if sink is not None and (k + 1) % every == 0:
                if fast_rows:
                    row[0] = t1
                    take(y, rec_idx, out=rec)
                    sink(row)
                else:
                    strings = self._fill_row(row, t1)
                    sink(row) if strings is None else sink(row, strings)
            if progress is not None and (k + 1) % progress_every == 0:
                progress(t1)
            if checkpoint is not None and (
                interrupted or (checkpoint_every and (k + 1) % checkpoint_every == 0)
            ):
                checkpoint(self)
            if interrupted:
                raise KeyboardInterrupt(f"{interrupted[0]} at t = {t1:.6g} s")

    # -- the master's own state (a checkpoint adds each FMU's serialised FMI state to it) -------
    def master_state(self) -> dict[str, Any]:
        """Everything the master itself carries between steps: the time reached, the steps done
        and every signal vector (outputs last read). Plain data (JSON/HDF5-storable); with each
        FMU's ``fmi2SerializeFMUstate`` bytes it is a checkpoint from which a run continues."""
        return {
            "time": float(getattr(self, "end_time", self.settings.start_time)),
            "steps_done": int(getattr(self, "steps_done", 0)),
            "signals": {
                t: list(v) if t == "String" else np.asarray(v).tolist()
                for t, v in self.signals.items()
            },
            "names": {t: [n for n, (tt, _) in self.index.items() if tt == t] for t in SIGNAL_TYPES},
        }

    def set_master_state(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`master_state` (same system: the signal names must match)."""
        names = {t: [n for n, (tt, _) in self.index.items() if tt == t] for t in SIGNAL_TYPES}
        if state["names"] != names:
            raise HexsimInputError("checkpoint", "was saved for a system with other signals")
        for t in ("Real", "Integer", "Boolean"):
            self.signals[t][:] = state["signals"][t]  # in place: the FMUs' buffers point here
        self.signals["String"][:] = state["signals"]["String"]
        self.end_time, self.steps_done = float(state["time"]), int(state["steps_done"])

    def fmu_times(self) -> dict[str, float]:
        """Seconds spent in each FMU's step calls (set inputs, doStep, get outputs)."""
        return {i.name: i.time_s for i in self.instances}

    def init_times(self) -> dict[str, float]:
        """Seconds spent instantiating and initialising each FMU."""
        return {i.name: i.init_time_s for i in self.instances}

    def close(self) -> None:
        """Terminate and free every instance, remove their folders."""
        for inst in getattr(self, "instances", []):
            inst.free()
        if self._own_workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def __enter__(self) -> Master:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
