"""FMU instances in worker processes, so that FMUs of one stage step at the same time.

Our pythonfmu FMUs run their Python in the host's interpreter, under its one GIL: in the
master's process they step one after another on one core. A :class:`RemoteInstance` is an FMU
instance (an ordinary :class:`~orchestrator.cosim.instance.FmuInstance`) living in a worker
process (:func:`serve`), behind the interface the master uses: start values, Real/typed
get/set, step, FMU state get/set/serialise, error reports, free. The master splits a step into
:meth:`RemoteInstance.start_step` (inputs sent) and :meth:`RemoteInstance.finish_step` (outputs
received into the signal vectors), and steps its own FMUs in between.

The channel is the worker's stdin/stdout pipes (the worker moves its own stdout to stderr, so
that nothing an FMU prints gets into the channel): frames of a 5-byte header (payload length,
kind) and a payload. The per-step frames carry packed doubles; everything else is pickled. The
master blocks in ``os.read`` while it waits (no spinning). Log records the worker's FMUs emit
come back as frames of their own and are logged in the master.

Failures: an FMU error in the worker is raised in the master as the same
:class:`~orchestrator.cosim.errors.FmuError` (the FMU's logged messages included); a worker that
dies gives :class:`WorkerDied` (an :class:`FmuError`) naming the FMU. Workers ignore SIGINT and
SIGTERM sent to the terminal's process group (they run in a session of their own): the master
ends them when it closes (also after Ctrl-C: a checkpoint on interrupt still reads their
state), and a worker whose master is gone sees the end of its input and exits.
"""

from __future__ import annotations

import logging
import os
import pickle
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time as _time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexsim_common.logs import get_logger
from orchestrator.cosim.errors import FmuError

log = get_logger("master")

_HEAD = struct.Struct("<IB")  # payload length, frame kind
_STEP = struct.Struct("<Hddid")  # slot, t, hs, substeps, t at the end (for the outputs' read)
_DONE = struct.Struct("<d")  # seconds the worker spent in the step
# frame kinds: master -> worker
CALL, STEP, QUIT = b"C"[0], b"S"[0], b"Q"[0]
# worker -> master
REPLY, FAILED, LOG = b"R"[0], b"E"[0], b"L"[0]
SINGLE_THREADED = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
QUIT_WAIT_S = 5.0  # a worker that has not exited this long after QUIT is killed
# the master retries a read this long before it blocks (a reply due soon); POSIX (select on pipes)
SPIN_S = 30e-6 if os.name == "posix" else 0.0


class WorkerDied(FmuError):
    """The worker process of an FMU is gone (crashed, killed) or broke the protocol."""

    def __init__(self, component: str, time: float, function: str, detail: str):
        self.detail = detail
        super().__init__(component, time, function, 4, [])
        self.args = (f"FMU '{component}' failed at t = {time:.6g} s: its worker process "
                     f"{detail} during {function}",)  # fmt: skip

    def __str__(self) -> str:
        return self.args[0]

    def __reduce__(self):
        return (WorkerDied, (self.component, self.time, self.function, self.detail))


class _Channel:
    """Framed messages over a pair of pipe file descriptors. With ``spin_s`` > 0 a read that
    finds nothing retries for that long before it blocks (a reply due within microseconds is
    taken without the cost of a sleep and wake-up)."""

    def __init__(self, rfd: int, wfd: int, spin_s: float = 0.0):
        self.rfd, self.wfd = rfd, wfd
        self.buf = bytearray()
        self.spin_ns = int(spin_s * 1e9)
        if self.spin_ns:
            os.set_blocking(rfd, False)

    def _read(self, n: int) -> bytes:
        if not self.spin_ns:
            return os.read(self.rfd, n)
        clock = _time.perf_counter_ns
        end = clock() + self.spin_ns
        while True:
            try:
                return os.read(self.rfd, n)
            except BlockingIOError:
                if clock() > end:
                    select.select([self.rfd], [], [])

    def send(self, kind: int, payload: bytes = b"") -> None:
        data = memoryview(_HEAD.pack(len(payload), kind) + payload)
        while data:
            data = data[os.write(self.wfd, data) :]

    def _fill(self, n: int) -> None:
        while len(self.buf) < n:
            chunk = self._read(max(65536, n - len(self.buf)))
            if not chunk:
                raise EOFError("the other end closed the channel")
            self.buf += chunk

    def recv(self) -> tuple[int, bytes]:
        self._fill(_HEAD.size)
        n, kind = _HEAD.unpack_from(self.buf)
        self._fill(_HEAD.size + n)
        payload = bytes(self.buf[_HEAD.size : _HEAD.size + n])
        del self.buf[: _HEAD.size + n]
        return kind, payload


def _worker_env() -> dict[str, str]:
    """The master's environment, its import path (the same code), BLAS single-threaded."""
    env = dict(os.environ)
    paths = [os.path.abspath(p) if p else os.getcwd() for p in sys.path]
    env["PYTHONPATH"] = os.pathsep.join(paths)
    env.update(dict.fromkeys(SINGLE_THREADED, "1"))
    return env


class WorkerProcess:
    """One worker process (:func:`serve`) and its channel; it hosts one or more instances."""

    def __init__(self, label: str):
        self.label = label
        self.unzip_root = Path(tempfile.mkdtemp(prefix="hexsim_worker_"))
        level = logging.getLogger("hexsim").getEffectiveLevel()
        self.proc = subprocess.Popen(
            [sys.executable, "-c", f"from orchestrator.cosim.worker import serve; serve({level})"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=_worker_env(),
            start_new_session=True, close_fds=True,
        )  # fmt: skip
        self.chan = _Channel(self.proc.stdout.fileno(), self.proc.stdin.fileno(), SPIN_S)
        self.pending = 0  # requests sent whose reply is not read yet
        self.broken = False

    def dead(self, name: str, t: float, function: str, why: BaseException | None) -> WorkerDied:
        """The error of a worker that stopped answering (its exit status if it exited)."""
        self.broken = True
        try:
            code = self.proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            code = None
        if code is None:
            detail = f"(pid {self.proc.pid}) stopped answering ({why})"
        elif code < 0:
            detail = f"(pid {self.proc.pid}) was killed by {signal.Signals(-code).name}"
        else:
            detail = f"(pid {self.proc.pid}) exited with status {code}"
        return WorkerDied(name, t, function, detail)

    def send(self, kind: int, payload: bytes, name: str, t: float, function: str) -> None:
        if self.broken:
            raise WorkerDied(name, t, function, f"(pid {self.proc.pid}) failed earlier")
        try:
            self.chan.send(kind, payload)
        except OSError as exc:  # BrokenPipeError: the worker is gone
            raise self.dead(name, t, function, exc) from None
        self.pending += 1

    def receive(self, name: str, t: float, function: str) -> bytes:
        """The payload of the next reply; a failure reply raised as its exception."""
        try:
            while True:
                kind, payload = self.chan.recv()
                if kind == LOG:
                    for logger, level, text in pickle.loads(payload):
                        logging.getLogger(logger).log(level, "%s", text)
                    continue
                break
        except (OSError, EOFError) as exc:
            raise self.dead(name, t, function, exc) from None
        except BaseException:
            self.broken = True  # e.g. a second Ctrl-C in the middle of a frame
            raise
        self.pending -= 1
        if kind == FAILED:
            raise pickle.loads(payload)
        if kind != REPLY:
            self.broken = True
            raise WorkerDied(name, t, function, f"sent an unknown frame {kind!r}")
        return payload

    def call(self, slot: int, name: str, t: float, method: str, *args) -> Any:
        """``method(*args)`` of instance ``slot`` in the worker (``slot`` -1: the worker)."""
        self.send(CALL, pickle.dumps((slot, method, args)), name, t, method)
        return pickle.loads(self.receive(name, t, method))

    def quit(self) -> None:
        """Ask the worker to free its instances and exit (:meth:`close` waits for it)."""
        if self.proc.poll() is None and not self.broken and not self.pending:
            try:
                self.chan.send(QUIT)
                self.pending = -1  # no reply comes; nothing more may be sent
            except OSError:
                pass

    def close(self) -> None:
        """Wait for the worker to exit after :meth:`quit` (or at once); kill it if it does not."""
        if self.proc.poll() is None:
            if self.pending == -1:
                try:
                    self.proc.wait(timeout=QUIT_WAIT_S)
                except subprocess.TimeoutExpired:
                    pass
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout):
            try:
                f.close()
            except OSError:
                pass
        shutil.rmtree(self.unzip_root, ignore_errors=True)


class RemoteInstance:
    """An FMU instance in a :class:`WorkerProcess`, with :class:`FmuInstance`'s interface.

    The master's serial code works on it unchanged (``set_real``, ``do_step``, ``get_real`` are
    calls into the worker); a parallel stage uses :meth:`start_step` and :meth:`finish_step`."""

    remote = True

    def __init__(self, name: str, fmu_path: Path, worker: WorkerProcess, slot: int):
        self.name, self.path = name, Path(fmu_path)
        self.worker, self.slot = worker, slot
        # the worker checks and unpacks the archive (as FmuInstance does) while the master
        # goes on; wait_open() takes its answer
        args = (slot, "open", (name, str(self.path), str(worker.unzip_root)))
        worker.send(CALL, pickle.dumps(args), name, 0.0, "open")
        self.md = None
        self.substeps = 1
        self.time_s = 0.0
        self.init_time_s = 0.0
        self.fatal = False
        self.typed_in: list = []
        self.typed_out: list = []
        self.comp = self.c_comp = None
        self.t = 0.0

    def wait_open(self) -> None:
        """The worker's answer to the opening (its error raised), then the model description."""
        from fmpy import read_model_description

        self.worker.receive(self.name, 0.0, "open")
        self.md = read_model_description(str(self.path))
        self.variables = {v.name: v for v in self.md.modelVariables}

    def _call(self, t: float, method: str, *args) -> Any:
        return self.worker.call(self.slot, self.name, t, method, *args)

    # -- FmuInstance's interface ----------------------------------------------------------------
    def instantiate(self, t0: float, t_stop: float) -> None:
        self.t = t0  # the time of the serial path's calls (for their error messages)
        self._call(t0, "instantiate", t0, t_stop)

    def set_start_values(self, t0: float, values: Mapping[str, Any]) -> None:
        self._call(t0, "set_start_values", t0, dict(values))

    def call(self, t: float, function: str, *args):
        return self._call(t, "call", t, function, *args)

    def exit_initialization_mode(self, t0: float) -> None:
        self._call(t0, "exit_initialization_mode", t0)

    def start_enter(self, t0: float, t_stop: float, values: Mapping[str, Any]) -> None:
        """Send: instantiate, set start values, enter initialisation mode, read the outputs (the
        master's first initialisation steps, :meth:`_Hosted.enter`); :meth:`finish_enter`."""
        self.t = t0
        args = (self.slot, "enter", (t0, t_stop, dict(values)))
        self.worker.send(CALL, pickle.dumps(args), self.name, t0, "fmi2Instantiate")

    def finish_enter(self, t0: float) -> None:
        """The answer to :meth:`start_enter`: the start outputs into the signal vectors."""
        real, typed, self.init_time_s = pickle.loads(
            self.worker.receive(self.name, t0, "fmi2EnterInitializationMode")
        )
        self.y_out[:] = np.frombuffer(real)
        self._put_typed(typed)

    def error(self, t: float, function: str, status: int) -> FmuError:
        return self._call(t, "error", t, function, status)

    def asked_to_stop(self) -> bool:
        return self._call(0.0, "asked_to_stop")

    def can_serialize(self) -> bool:
        cs = self.md.coSimulation
        return bool(cs.canGetAndSetFMUstate and cs.canSerializeFMUstate)

    def serialized_state(self, t: float) -> bytes:
        return self._call(t, "serialized_state", t)

    def restore_state(self, t: float, blob: bytes) -> None:
        self._call(t, "restore_state", t, blob)

    def bind_buffers(
        self,
        inputs: Mapping[str, Sequence[str]],
        outputs: Mapping[str, Sequence[str]],
        signals: Mapping[str, Any],
        offsets: Mapping[str, int],
        sources: Mapping[str, Sequence[int]],
    ) -> None:
        """As :meth:`FmuInstance.bind_buffers`; the worker binds the same names to its own
        vectors (outputs first, then inputs, per type) and the proxy moves the values."""
        self.signals = signals
        r_in, r_out = list(inputs.get("Real", ())), list(outputs.get("Real", ()))
        self.n_in, self.n_out = len(r_in), len(r_out)
        self.src = np.asarray(sources.get("Real", ()), dtype=np.intp)
        self.u = np.zeros(self.n_in)
        self.gather, self.in_buf = True, self.u  # for the master's serial _set
        self.in_vr = self.c_n_in = self.out_vr = self.c_n_out = self.out_ptr = None
        off = offsets.get("Real", 0)
        self.y_out = signals["Real"][off : off + self.n_out]  # a view: written in place
        self.typed_in = [(t, np.asarray(sources[t], dtype=np.intp))
                         for t in ("Integer", "Boolean", "String") if inputs.get(t)]  # fmt: skip
        self.typed_out = [(t, offsets[t], len(outputs[t]))
                          for t in ("Integer", "Boolean", "String") if outputs.get(t)]  # fmt: skip
        self._typed = bool(self.typed_in or self.typed_out)
        names = {k: list(v) for k, v in inputs.items()}, {k: list(v) for k, v in outputs.items()}
        self._call(0.0, "bind", *names)

    def _typed_inputs(self) -> list:
        sig = self.signals
        return [[sig[t][i] for i in src] if t == "String" else sig[t][src].tolist()
                for t, src in self.typed_in]  # fmt: skip

    def _put_typed(self, values: list) -> None:
        for (t, off, n), vals in zip(self.typed_out, values, strict=True):
            self.signals[t][off : off + n] = vals

    # the master's serial path (Master._set, _advance, _get) calls these three
    def set_real(self) -> int:
        self._call(self.t, "put_inputs", self.t, self.u.tobytes(), None)
        return 0

    def do_step(self, t: float, hs: float) -> int:
        self.t = t + hs
        return self._call(t, "do_step", t, hs)

    def get_real(self) -> int:
        self.y_out[:] = np.frombuffer(self._call(self.t, "outputs", self.t, False)[0])
        return 0

    def set_typed(self, t: float, signals: Mapping[str, Any]) -> None:
        self._call(t, "put_inputs", t, None, self._typed_inputs())

    def get_typed(self, t: float, signals: Mapping[str, Any]) -> None:
        self._put_typed(self._call(t, "outputs", t, True)[1])

    # -- the parallel path ----------------------------------------------------------------------
    def start_step(self, y: np.ndarray, t: float, m: int, hs: float, t_end: float) -> None:
        """Send the inputs (from ``y`` at ``t``) and ``m`` sub-steps ``hs`` to the worker."""
        head = _STEP.pack(self.slot, t, hs, m, t_end)
        payload = head + y[self.src].tobytes() if self.n_in else head
        if self._typed:
            payload += pickle.dumps(self._typed_inputs())
        self.worker.send(STEP, payload, self.name, t, "fmi2DoStep")

    def finish_step(self, t: float) -> None:
        """Receive the step's outputs into the signal vectors (or raise its error)."""
        reply = self.worker.receive(self.name, t, "fmi2DoStep")
        (spent,) = _DONE.unpack_from(reply)
        self.time_s += spent
        end = _DONE.size + 8 * self.n_out
        self.y_out[:] = np.frombuffer(reply, dtype=np.float64, count=self.n_out,
                                      offset=_DONE.size)  # fmt: skip
        if self._typed:
            self._put_typed(pickle.loads(reply[end:]))

    def free(self) -> None:
        """Nothing here: the worker frees its instances when it quits (WorkerProcess.quit)."""


# -- the worker process ---------------------------------------------------------------------------
class _Hosted:
    """The worker's side of one instance: an :class:`FmuInstance` on vectors of its own."""

    def __init__(self, name: str, path: str, unzip_root: str):
        from orchestrator.cosim.instance import FmuInstance
        from orchestrator.cosim.master import Master

        self.inst = FmuInstance(name, Path(path), Path(unzip_root))

        class Local:  # the master's own set/step/get, on this worker's vectors
            _set, _get, _advance = Master._set, Master._get, Master._advance
            _step_failed = Master._step_failed

        self.local = Local()
        self.n_in = self.n_out = 0

    def __getattr__(self, method: str):  # instantiate, call, serialized_state, ... as they are
        return getattr(self.inst, method)

    def bind(self, inputs: dict, outputs: dict) -> None:
        from orchestrator.cosim.instance import SIGNAL_TYPES

        signals: dict[str, Any] = {}
        offsets, sources = {}, {}
        for t in SIGNAL_TYPES:
            n_out, n_in = len(outputs.get(t, ())), len(inputs.get(t, ()))
            n = n_out + n_in
            dtype = np.float64 if t == "Real" else np.int32
            signals[t] = [""] * n if t == "String" else np.zeros(n, dtype=dtype)
            offsets[t], sources[t] = 0, list(range(n_out, n))
        self.inst.bind_buffers(inputs, outputs, signals, offsets, sources)
        self.signals = self.local.signals = signals
        self.y = self.local.y = signals["Real"]
        self.n_out, self.n_in = len(outputs.get("Real", ())), len(inputs.get("Real", ()))
        self.typed_in = [(t, len(outputs.get(t, ()))) for t in ("Integer", "Boolean", "String")
                         if inputs.get(t)]  # fmt: skip
        self.typed_out = [(t, len(outputs[t])) for t in ("Integer", "Boolean", "String")
                          if outputs.get(t)]  # fmt: skip

    def put_inputs(self, t: float, real: bytes | None, typed: list | None) -> None:
        """The master's _set: inputs into this worker's vectors, then into the FMU."""
        if real is not None and self.n_in:
            self.y[self.n_out :] = np.frombuffer(real, dtype=np.float64, count=self.n_in)
        for (vtype, start), vals in zip(self.typed_in, typed or (), strict=False):
            self.signals[vtype][start : start + len(vals)] = vals
        self.local._set(self.inst, t)

    def outputs(self, t: float, typed: bool) -> tuple[bytes, list]:
        """The master's _get: the FMU's outputs, Real packed (and the typed ones)."""
        self.local._get(self.inst, t)
        typed_values = [list(self.signals[vt][:n]) for vt, n in self.typed_out] if typed else []
        return self.y[: self.n_out].tobytes(), typed_values

    def exit_initialization_mode(self, t0: float) -> None:
        self.inst.exit_initialization_mode(t0)

    def enter(self, t0: float, t_stop: float, values: dict) -> tuple[bytes, list, float]:
        """The master's first initialisation steps (Master.initialize) for this instance: the
        start outputs, and the seconds it took."""
        c0 = _time.perf_counter()
        self.inst.instantiate(t0, t_stop)
        self.inst.set_start_values(t0, values)
        self.inst.call(t0, "enterInitializationMode")
        real, typed = self.outputs(t0, True)
        return real, typed, _time.perf_counter() - c0

    def do_step(self, t: float, hs: float) -> int:
        """One fmi2DoStep, its status returned (the master's serial path judges it)."""
        return self.inst.do_step(t, hs)

    def step(self, payload: bytes) -> bytes:
        c0 = _time.perf_counter()
        _, t, hs, m, t_end = _STEP.unpack_from(payload)
        end = _STEP.size + 8 * self.n_in
        if self.n_in:
            self.y[self.n_out :] = np.frombuffer(payload, dtype=np.float64, count=self.n_in,
                                                 offset=_STEP.size)  # fmt: skip
        for (vtype, start), vals in zip(self.typed_in, pickle.loads(payload[end:]) if
                                        self.typed_in else (), strict=True):  # fmt: skip
            self.signals[vtype][start : start + len(vals)] = vals
        self.local._advance(self.inst, t, m, hs)
        self.local._get(self.inst, t_end)
        out = _DONE.pack(_time.perf_counter() - c0) + self.y[: self.n_out].tobytes()
        if self.typed_out:
            out += pickle.dumps([list(self.signals[vt][:n]) for vt, n in self.typed_out])
        return out


class _LogRelay(logging.Handler):
    """Collects the worker's log records; they travel to the master before each reply."""

    def __init__(self, level: int):
        super().__init__(level)
        self.records: list[tuple[str, int, str]] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append((record.name, record.levelno, record.getMessage()))


def _portable(exc: BaseException) -> BaseException:
    """``exc`` if it survives pickling, else a RuntimeError saying what it was."""
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:  # noqa: BLE001 - an exception class pickle cannot rebuild
        return RuntimeError(f"in the worker process: {type(exc).__name__}: {exc}")


def serve(level: int = logging.WARNING) -> None:
    """The worker's loop: host instances, answer the master's frames until QUIT or its end."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    rfd, wfd = os.dup(0), os.dup(1)
    os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
    os.dup2(2, 1)  # an FMU's print goes to stderr, not into the channel
    sys.stdout = sys.stderr
    chan = _Channel(rfd, wfd)
    relay = _LogRelay(level)
    root = logging.getLogger("hexsim")
    root.setLevel(level)
    root.handlers[:] = [relay]
    root.propagate = False
    hosted: dict[int, _Hosted] = {}
    while True:
        try:
            kind, payload = chan.recv()
        except EOFError:
            break  # the master is gone
        if kind == QUIT:
            break
        try:
            if kind == STEP:
                (slot,) = struct.unpack_from("<H", payload)
                out = hosted[slot].step(payload)
            else:
                slot, method, args = pickle.loads(payload)
                if method == "open":
                    hosted[slot] = _Hosted(*args)
                    result = None
                elif slot < 0:  # the worker itself: "ping" (round-trip latency), "pid"
                    result = os.getpid() if method == "pid" else None
                else:
                    result = getattr(hosted[slot], method)(*args)
                out = pickle.dumps(result)
            reply = REPLY
        except Exception as exc:  # noqa: BLE001 - every failure goes back to the master
            out, reply = pickle.dumps(_portable(exc)), FAILED
        if relay.records:
            chan.send(LOG, pickle.dumps(relay.records))
            relay.records = []
        chan.send(reply, out)
    for h in hosted.values():
        h.inst.free()
    sys.stderr.flush()
    os._exit(0)  # no interpreter teardown: the master waits for this exit (unzip folder in use)
