"""The fixed-step FMI 2.0 co-simulation algorithm: :class:`Master` couples FMU instances.

It knows the FMUs only through their ``modelDescription.xml``: the system file says which FMUs,
which outputs feed which inputs and which parameter values to bind; the scenario adds start
values. Each communication step ``h`` goes through the algorithm's *stages*; in a stage every
FMU of the stage advances (its inputs set from the signal vectors, then its sub-steps), then the
stage's outputs are read. The two algorithms differ only in their stages:

- **Jacobi**: one stage of all FMUs: every FMU gets the others' outputs at t, all step
  t -> t+h, then all outputs are read;
- **Gauss-Seidel**: in a configurable order, each FMU gets the newest outputs (those of FMUs
  already stepped to t+h), steps, and its outputs are read at once; consecutive FMUs none of
  which reads another's outputs share a stage (same results: hexplatform [hydro], [turbine,
  mooring]).

With ``workers`` (:func:`~orchestrator.cosim.settings.worker_lanes`) >= 2, FMUs of a stage beyond
its first step in worker processes (:mod:`orchestrator.cosim.worker`) at the same time as the
master's own, bit-identical to stepping them one after another: our pythonfmu FMUs all run in
the host's interpreter under one GIL, so in one process they can only take turns.

An FMU with a step multiple ``n`` (multi-rate) does ``n`` sub-steps of ``h/n`` per communication
step, its inputs held. Signals of the four FMI 2.0 base types move (enumerations as Integer) in
one preallocated vector per type (Real: ``y``), which the instances read into and gather from
(:mod:`orchestrator.cosim.instance`).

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

import fnmatch
import time as _time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hexsim_common.logs import get_logger
from orchestrator.cosim.checks import check_system
from orchestrator.cosim.errors import DivergenceError, FmuEndedRun
from orchestrator.cosim.inprocess import deferred_signals
from orchestrator.cosim.instance import SIGNAL_TYPES, FmuInstance, signal_type
from orchestrator.cosim.settings import MasterSettings, RunResult, worker_lanes
from orchestrator.cosim.ssp import SystemDescription

log = get_logger("master")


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
    ):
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
        self.instances: list[FmuInstance] = []
        self.workers: list = []  # worker processes (orchestrator.cosim.worker)
        try:
            place = self._placement()
            for c in system.components:  # each archive checked once, where it is unpacked
                inst = self._instance(c.name, c.fmu_path, place.get(c.name))
                inst.substeps = int(settings.substeps.get(c.name, 1))
                self.instances.append(inst)
            for inst in self.instances:
                if inst.remote:
                    inst.wait_open()
            mds = {i.name: i.md for i in self.instances}
            self.notes = check_system(system, mds, self.start_values)
            for note in self.notes:
                log.info("check: %s", note)
            self.records = resolve_records(settings.record, self.instances)
            self._layout()
        except BaseException:
            self.close()
            raise

    # -- stages and where each FMU steps -------------------------------------------------------
    def stage_names(self) -> list[list[str]]:
        """The algorithm: the components of each stage of a communication step. Jacobi: one
        stage of all. Gauss-Seidel: the settings' order, cut into stages of consecutive FMUs
        none of which reads another's outputs (an FMU whose inputs come from an earlier member
        opens a new stage). Within a stage every FMU's inputs are the same whether its members
        step one after another or at once, so the results are those of the serial order."""
        s = self.settings
        names = [c.name for c in self.system.components]
        if s.algorithm != "gauss-seidel":
            return [names]
        feeds = {(c.start_element, c.end_element) for c in self.system.connections}
        stages: list[list[str]] = []
        for name in s.order or names:
            if stages and not any((a, name) in feeds for a in stages[-1]):
                stages[-1].append(name)
            else:
                stages.append([name])
        return stages

    def _placement(self) -> dict[str, int]:
        """Component -> worker number, for those that step in a worker process. With ``n``
        lanes (:func:`worker_lanes`), the first FMU of each stage stays in the master and the
        others are dealt to the ``n - 1`` workers in turn."""
        s = self.settings
        stages = self.stage_names()
        n_steps = int(round((s.stop_time - s.start_time) / s.step))
        lanes = worker_lanes(s.workers, n_steps, max(len(st) for st in stages), s.algorithm)
        self.lanes = lanes
        if lanes < 2:
            return {}
        return {name: k % (lanes - 1) for st in stages for k, name in enumerate(st[1:])}

    def _instance(self, name: str, path, worker: int | None):
        """An FMU instance in this process, or (``worker`` k) in worker process k."""
        if worker is None:
            return FmuInstance(name, path)
        from orchestrator.cosim.worker import RemoteInstance, WorkerProcess

        while len(self.workers) <= worker:
            self.workers.append(WorkerProcess(f"worker {len(self.workers)}"))
        proc = self.workers[worker]
        slot = sum(1 for i in self.instances if i.remote and i.worker is proc)
        return RemoteInstance(name, path, proc, slot)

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
        self._limit2 = self.settings.divergence_limit**2  # inf if it overflows: still exact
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
            st = inst.get_real()
            if st > 1:
                raise inst.error(t, "fmi2GetReal", st)
        if inst.typed_out:
            inst.get_typed(t, self.signals)

    def _set(self, inst: FmuInstance, t: float) -> None:
        if inst.n_in:
            if inst.gather:
                np.take(self.y, inst.src, out=inst.u)
            st = inst.set_real()
            if st > 1:
                raise inst.error(t, "fmi2SetReal", st)
        if inst.typed_in:
            inst.set_typed(t, self.signals)

    def stages(self) -> list[list[FmuInstance]]:
        """The instances of each stage of :meth:`stage_names`. In each stage every FMU advances
        (:meth:`_advance`; those in workers at the same time as the master's), then the stage's
        outputs are read."""
        by_name = {i.name: i for i in self.instances}
        return [[by_name[n] for n in stage] for stage in self.stage_names()]

    def _advance(self, inst: FmuInstance, t: float, m: int, hs: float) -> None:
        """``inst``'s inputs set from the signal vectors at ``t``, then ``m`` sub-steps ``hs``."""
        self._set(inst, t)
        if m == 1:  # t + 0 * hs is t
            st = inst.do_step(t, hs)
            if st > 1:
                raise self._step_failed(inst, t, st)
            return
        for j in range(m):
            st = inst.do_step(t + j * hs, hs)
            if st > 1:
                raise self._step_failed(inst, t + j * hs, st)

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
        values = {}
        for inst in self.instances:
            values[inst.name] = {k: v for k, (_, v) in
                                 self.system.component(inst.name).parameters.items()}  # fmt: skip
            values[inst.name].update(self.start_values.get(inst.name, {}))
        remote = [inst for inst in self.instances if inst.remote]
        for inst in remote:  # the same steps in the workers, meanwhile (RemoteInstance.enter)
            inst.start_enter(t0, s.stop_time, values[inst.name])
        for inst in self.instances:
            if inst.remote:
                continue
            c0 = clock()
            inst.instantiate(t0, s.stop_time)
            inst.set_start_values(t0, values[inst.name])
            inst.call(t0, "enterInitializationMode")
            self._get(inst, t0)  # start outputs, so that inputs have sensible values
            inst.init_time_s = clock() - c0
        for inst in remote:
            inst.finish_enter(t0)
        for inst in self.order:
            c0 = clock()
            self._set(inst, t0)
            inst.exit_initialization_mode(t0)
            self._get(inst, t0)
            inst.init_time_s += clock() - c0
        self._check_finite(t0)

    def _check_finite(self, t: float) -> None:
        y = self.y
        if y.size == 0 or y @ y < self._limit2:  # sum of squares < limit^2: every |y| < limit
            return
        np.abs(y, out=self._abs)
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
        with deferred_signals() as interrupted:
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
        # per stage: the master's own instances, and those in workers (started first, their
        # outputs received after the master's own have been read)
        stages = [([(i, i.substeps, h / i.substeps) for i in stage if not i.remote],
                   [(i, i.substeps, h / i.substeps) for i in stage if i.remote])
                  for stage in self.stages()]  # fmt: skip
        clock = _time.perf_counter
        for k in range(k0, n_steps):
            t = t0 + k * h
            for stage, remote in stages:
                for inst, m, hs in remote:
                    inst.start_step(y, t, m, hs, t + h)
                for inst, m, hs in stage:
                    c0 = clock()
                    self._advance(inst, t, m, hs)
                    inst.time_s += clock() - c0
                for inst, _, _ in stage:
                    c0 = clock()
                    self._get(inst, t + h)
                    inst.time_s += clock() - c0
                for inst, _, _ in remote:
                    inst.finish_step(t)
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
        """Terminate and free every instance (their unzip folders stay for later runs)."""
        for proc in getattr(self, "workers", []):
            proc.quit()  # they free their instances and exit meanwhile
        for inst in getattr(self, "instances", []):
            inst.free()
        for proc in getattr(self, "workers", []):
            proc.close()

    def __enter__(self) -> Master:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
