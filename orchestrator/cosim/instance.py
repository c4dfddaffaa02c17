"""One FMU instance of a co-simulation, on FMPy's low-level API (``FMU2Slave``).

An :class:`FmuInstance` checks and unpacks its FMU into a folder of its own (the unzip registry
of :mod:`orchestrator.cosim.inprocess`), receives its log messages, and resolves its value
references once: Real outputs are read by ``fmi2GetReal`` straight into the master's
preallocated signal vector, Real inputs are gathered from it with one ``numpy.take`` into a
preallocated ctypes buffer; Integer and Boolean signals likewise in int32 vectors, String
signals in a list. The three per-step calls (``set_real``, ``do_step``, ``get_real``) are bound
once: for an FMU of hexsim's runtime its own C functions (``hexsim_fmi2_host_calls``, which also
gather the inputs), for any other through ctypes. Any failing FMI call becomes an
:class:`~orchestrator.cosim.errors.FmuError` naming the FMU, the time, the call and the messages
the FMU logged.
"""

from __future__ import annotations

import ctypes
import shutil
from collections import deque
from collections.abc import Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from hexsim_common.errors import HexsimInputError
from hexsim_common.logs import get_logger
from orchestrator.cosim import inprocess
from orchestrator.cosim.errors import FmuError
from orchestrator.cosim.safezip import check_archive

log = get_logger("master")

SIGNAL_TYPES = ("Real", "Integer", "Boolean", "String")  # FMI 2.0 base types (enum: Integer)
_FMI2_TERMINATED = 3  # fmi2StatusKind fmi2Terminated


def signal_type(var) -> str:
    """The base type a variable's signal moves as (an enumeration is an Integer)."""
    return "Integer" if var.type == "Enumeration" else var.type


class FmuInstance:
    """One FMU instance: unpacked in its own folder, with its log and its fast call buffers.

    The archive is checked (:func:`~orchestrator.cosim.safezip.check_archive`) before anything
    of it is read; ``md`` is its model description if already read, ``unzip_root`` the folder
    of the unzip folders (default: the process's own, removed at exit).
    """

    remote = False  # in this process (orchestrator.cosim.worker.RemoteInstance: in a worker)

    def __init__(self, name: str, fmu_path: Path, unzip_root: Path | None = None, md=None):
        self.name = name
        self.path = Path(fmu_path)
        self.unzipdir, fresh = inprocess.unzip_dir(name, self.path, unzip_root)
        try:
            self._open(fresh, md)
        except BaseException:
            inprocess.release_unzip_dir(self.unzipdir)
            raise

    def _open(self, fresh: bool, md) -> None:
        from fmpy import calloc, extract, free, read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        check_archive(self.path, self.unzipdir)
        self.md = md or read_model_description(str(self.path))
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.messages: deque[str] = deque(maxlen=20)
        if fresh:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            extract(str(self.path), self.unzipdir)
            inprocess.mark_extracted(self.unzipdir, self.path)
        from fmpy import platform, sharedLibraryExtension

        lib = f"binaries/{platform}/{self.md.coSimulation.modelIdentifier}{sharedLibraryExtension}"
        if not (self.unzipdir / lib).is_file():
            raise HexsimInputError(f"{self.name} ({self.path})", f"the FMU has no {lib}")
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(self.unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        cb = fmi2CallbackFunctions()
        cb.logger = inprocess.shared_logger(fmi2CallbackLoggerTYPE)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(cb))
        except Exception:  # noqa: BLE001 - without the proxy messages are unformatted
            pass
        self._callbacks = cb
        inprocess.add_log_sink(self.name, self._on_log)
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
        inprocess.isolate_python_modules(self.unzipdir)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)
        self.instantiated = True
        self.comp = self.fmu.component
        self.c_comp = ctypes.c_void_p(self.comp)  # for the raw calls (see bind_buffers)
        self.call(t0, "setupExperiment", None, t0, t_stop)
        self._bind_calls()

    def exit_initialization_mode(self, t0: float) -> None:
        """``fmi2ExitInitializationMode``; an error logged during it fails it too (pythonfmu
        ignores a failed exit_initialization_mode)."""
        self.worst = 0
        self.call(t0, "exitInitializationMode")
        if self.worst >= 3:
            raise self.error(t0, "fmi2ExitInitializationMode", self.worst)

    def set_start_values(self, t0: float, values: Mapping[str, Any]) -> None:
        """Set parameter and input start values (before initialisation mode)."""
        groups: dict[str, tuple[list, list]] = {}
        for name, value in values.items():
            v = self.variables[name]
            vtype = signal_type(v)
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
        self.c_n_in, self.c_n_out = ctypes.c_size_t(self.n_in), ctypes.c_size_t(self.n_out)
        self.in_vr = vrs(r_in)
        self.src = np.asarray(sources.get("Real", ()), dtype=np.intp)
        y = signals["Real"]
        self._signals = y.ctypes.data  # the master's Real signal vector (never reallocated)
        # inputs whose sources follow one another in y are passed from y itself; else gathered
        # (by the master with np.take before set_real, or by hexsim's set_real itself)
        self.gather = bool(self.n_in) and not np.array_equal(
            self.src, self.src[0] + np.arange(self.n_in)
        )
        if self.gather:
            self.in_buf = (c_double * self.n_in)()
            self.u = np.ctypeslib.as_array(self.in_buf)
        else:
            self.u = np.empty(0)
            start = y.ctypes.data + 8 * int(self.src[0]) if self.n_in else y.ctypes.data
            self.in_buf = ctypes.cast(start, ctypes.POINTER(c_double))
        self.out_vr = vrs(r_out)
        self.out_ptr = ctypes.cast(
            y.ctypes.data + 8 * offsets.get("Real", 0), ctypes.POINTER(c_double)
        )
        # fmi2Set/GetReal without fmpy's argtypes (no conversion per argument: the arguments
        # are ctypes objects already, c_comp and c_n_*); fmi2DoStep with them (Python floats)
        raw = ctypes.CDLL(self.fmu.dll._name, handle=self.fmu.dll._handle)
        self.f_set, self.f_get = raw.fmi2SetReal, raw.fmi2GetReal
        self.f_set.restype = self.f_get.restype = ctypes.c_int
        self.f_step = self.fmu.dll.fmi2DoStep
        if self.instantiated:
            self._bind_calls()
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

    def _bind_calls(self) -> None:
        """The master's per-step calls, bound to the instance and the buffers: ``set_real()``
        (fmi2SetReal of the inputs), ``do_step(t, h)``, ``get_real()`` (fmi2GetReal of the
        outputs), each returning the status. From hexsim's runtime (``hexsim_fmi2_host_calls``:
        C functions called with the GIL held, no ctypes conversion), else over ctypes."""
        if not hasattr(self, "in_vr"):
            return  # bind_buffers comes later and binds them
        dll = ctypes.PyDLL(self.fmu.dll._name, handle=self.fmu.dll._handle)
        host = getattr(dll, "hexsim_fmi2_host_calls", None)
        if host is not None:
            vr, dbl = ctypes.POINTER(ctypes.c_uint), ctypes.POINTER(ctypes.c_double)
            host.argtypes = [ctypes.c_void_p, vr, ctypes.c_size_t, dbl, ctypes.c_void_p,
                             ctypes.c_void_p, vr, ctypes.c_size_t, dbl]  # fmt: skip
            host.restype = ctypes.py_object
            src = self.src.ctypes.data if self.gather else None  # it gathers them itself
            self.set_real, self.do_step, self.get_real = host(
                self.c_comp, self.in_vr, self.n_in, self.in_buf, src, self._signals,
                self.out_vr, self.n_out, self.out_ptr)  # fmt: skip
            self.gather = False
            return
        f_set, f_get, f_step, comp = self.f_set, self.f_get, self.f_step, self.comp
        self.set_real = partial(f_set, self.c_comp, self.in_vr, self.c_n_in, self.in_buf)
        self.get_real = partial(f_get, self.c_comp, self.out_vr, self.c_n_out, self.out_ptr)
        self.do_step = lambda t, h: f_step(comp, t, h, 1)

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
        inprocess.remove_log_sink(self.name, self._on_log)
        inprocess.release_unzip_dir(self.unzipdir)
