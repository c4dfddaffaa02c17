"""The engine behind ``hexsim run`` and the Python API: scenario -> master -> result file."""

from __future__ import annotations

import json
import shutil
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import h5py

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hexsim_common.logs import get_logger
from orchestrator import checkpoints
from orchestrator.checkpoints import check_serializable, checkpoint_steps
from orchestrator.cosim import DivergenceError, FmuError, Master, MasterSettings
from orchestrator.cosim.ssp import SystemDescription, read_ssp
from orchestrator.results import ResultWriter, check_writable, is_result_file, read_meta
from orchestrator.scenarios import DEFAULT_SYSTEM, Scenario

log = get_logger("run")
SAME_RESULTS = ("workers",)  # run settings that change no result: a resume may differ in them


@dataclass
class RunOutcome:
    """What a run left: the file, whether it finished, and why not."""

    path: Path
    complete: bool
    end_time: float
    n_steps: int
    wall_time_s: float
    fmu_time_s: dict[str, float] = field(default_factory=dict)
    fmu_init_s: dict[str, float] = field(default_factory=dict)
    stop_reason: str = ""
    error: BaseException | None = None

    @property
    def realtime_factor(self) -> float:
        return self.end_time / self.wall_time_s if self.wall_time_s > 0 else float("nan")


def resolve_system(scenario: Scenario, fmus_dir: str | Path | None, build: bool) -> Path:
    """The system file of ``scenario``; the built-in system is built first if missing/stale."""
    from orchestrator.hexplatform import default_fmus_dir, ensure_built

    fmus_dir = Path(fmus_dir or default_fmus_dir())
    if scenario.system == DEFAULT_SYSTEM and build:
        return ensure_built(fmus_dir)
    return scenario.system_path(fmus_dir)


def settings_for(scenario: Scenario) -> MasterSettings:
    return MasterSettings(
        start_time=scenario.start,
        stop_time=scenario.start + scenario.duration,
        step=scenario.step,
        algorithm=scenario.algorithm,
        order=scenario.order,
        substeps=scenario.substeps,
        record=scenario.outputs,
        record_every=scenario.record_every,
        divergence_limit=scenario.divergence_limit,
        workers=scenario.workers,
    )


def run_scenario(
    scenario: Scenario,
    out: str | Path,
    system: str | Path | SystemDescription | None = None,
    fmus_dir: str | Path | None = None,
    build: bool = True,
    progress: Callable[[float], None] | None = None,
    chunk_rows: int = 4096,
    force: bool = False,
    checkpoint_every: float | None = None,
    keep_checkpoints: int = 2,
    workers: int | str | None = None,
) -> RunOutcome:
    """Run ``scenario`` and write ``out``; FMU errors and divergence end it early (returned in
    ``error``), Ctrl-C and SIGTERM too (then re-raised). The file is closed and marked in every
    case. An existing ``out`` that is not a hexsim result is refused unless ``force``.

    ``checkpoint_every`` [s of simulated time]: save the system's state into ``out`` that often
    (and on Ctrl-C/SIGTERM), keeping the newest ``keep_checkpoints``; :func:`resume_run`
    continues from the newest. ``workers`` overrides the scenario's (same results either way).
    """
    check_writable(out, force)
    every = checkpoint_steps(checkpoint_every, scenario.step)
    _check_keep(keep_checkpoints)
    workdir = Path(tempfile.mkdtemp(prefix="hexsim_run_"))
    try:
        desc = _system(system, scenario, fmus_dir, build, workdir)
        start_values = scenario.start_values()
        settings = settings_for(scenario)
        if workers is not None:
            settings.workers = workers
        master = Master(desc, settings, start_values)
        try:
            if every:
                check_serializable(master)
            meta = {
                "scenario_name": scenario.name,
                "scenario_toml": scenario.text,
                "overrides": scenario.overrides,
                "system_file": str(desc.path or ""),
                "system_ssd": desc.ssd_text,
                "fmu_guids": master.guids(),
                "start_values": start_values,
                "algorithm": scenario.algorithm,
                "step": scenario.step,
                "start_time": scenario.start,
                "stop_time": scenario.start + scenario.duration,
                "check_notes": master.notes,  # e.g. inputs left at their start value
                "run_settings": settings_record(settings),
                "checkpoint_every": float(checkpoint_every or 0.0),
                "keep_checkpoints": keep_checkpoints,
            }
            writer = ResultWriter(
                out, master.records, master.units(), master.descriptions(), meta, chunk_rows,
                types=master.record_types,
            )
            log.info(
                "initialising %s; then %g s at h = %g s (%s)",
                ", ".join(c.name for c in desc.components), scenario.duration, scenario.step,
                scenario.algorithm,
            )  # fmt: skip
            outcome = _execute(master, writer, Path(out), progress, every, keep_checkpoints)
        finally:
            master.close()
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    return _finish(outcome, out)


def _system(system, scenario, fmus_dir, build, workdir: Path) -> SystemDescription:
    if isinstance(system, SystemDescription):
        return system
    path = Path(system) if system else resolve_system(scenario, fmus_dir, build)
    return read_ssp(path, workdir)


def _check_keep(keep: int) -> None:
    if not (isinstance(keep, int) and keep >= 1):
        raise HexsimInputError("--keep-checkpoints", f"must be an integer >= 1, got {keep!r}")


def settings_record(settings: MasterSettings) -> dict:
    """The master settings as plain (JSON) data, to rebuild them on resume."""
    d = asdict(settings)
    d["record"] = list(d["record"])
    d["order"] = list(d["order"]) if d["order"] is not None else None
    d["substeps"] = dict(d["substeps"])
    return d


def _execute(master: Master, writer: ResultWriter, out: Path, progress, every: int, keep: int,
             resume: Callable[[Master], None] | None = None) -> RunOutcome:  # fmt: skip
    """Step ``master`` into ``writer`` (checkpointing every ``every`` steps) and close the file."""

    def checkpoint(m: Master) -> None:
        t = writer.write_checkpoint(m, keep)
        log.info("checkpoint at t = %.6g s in %s", t, out)

    error: BaseException | None = None
    try:
        res = master.run(sink=writer.append, progress=progress,
                         checkpoint=checkpoint if every else None, checkpoint_every=every,
                         resume=resume)  # fmt: skip
        complete, reason, wall = True, res.stop_reason, res.wall_time_s
    except (FmuError, DivergenceError, KeyboardInterrupt) as exc:
        error = exc
        complete, reason = False, f"{type(exc).__name__}: {exc}"
        wall = float("nan")
    outcome = RunOutcome(
        out,
        complete,
        getattr(master, "end_time", master.settings.start_time),
        getattr(master, "steps_done", 0),
        wall if complete else master_wall(master),
        master.fmu_times(),
        master.init_times(),
        reason,
        error,
    )
    writer.close(
        complete,
        reason,
        end_time=outcome.end_time,
        n_steps=outcome.n_steps,
        wall_time_s=outcome.wall_time_s,
        fmu_time_s=outcome.fmu_time_s,
        fmu_init_s=outcome.fmu_init_s,
    )
    return outcome


def _finish(outcome: RunOutcome, out) -> RunOutcome:
    error = outcome.error
    if isinstance(error, KeyboardInterrupt):
        log.warning("interrupted at t = %.3f s; %s is marked incomplete", outcome.end_time, out)
        raise error
    if error is not None:
        log.error("run stopped: %s", error)
    return outcome


def resume_run(
    path: str | Path,
    system: str | Path | SystemDescription | None = None,
    scenario: Scenario | None = None,
    progress: Callable[[float], None] | None = None,
    chunk_rows: int = 4096,
    overrides: Mapping[str, Any] | None = None,
    stop_time: float | None = None,
    extra_meta: Mapping[str, Any] | None = None,
    workers: int | str | None = None,
) -> RunOutcome:
    """Continue the stopped run of result file ``path`` from its newest checkpoint: rows after
    it are removed, the FMUs are initialised as before and given their saved states, the run
    goes on to its stop time in the same file (bit-identical to an uninterrupted run).

    Refused (with a clear error): a file without a checkpoint or already complete, a
    ``scenario`` whose settings or start values differ from the run's, a system (``system``, or
    the run's ``system_file``) whose FMU GUIDs differ. ``overrides`` and ``stop_time`` are
    :func:`orchestrator.api.branch`'s (tunable parameters and free inputs set after the restore);
    ``workers`` overrides the run's (it changes no result).
    """
    path = Path(path)
    if not path.is_file():
        raise HexsimInputError(str(path), "no such result file")
    if not is_result_file(path):
        raise HexsimInputError(str(path), "not a hexsim result file (HDF5 with /timeseries)")
    meta = read_meta(path)
    ckpt = checkpoints.read_latest(path)
    if "run_settings" not in meta:
        raise HexsimInputError(str(path), "was written without the run settings a resume needs")
    if meta.get("complete") and stop_time is None:
        raise HexsimInputError(str(path), "is a complete run: nothing to continue")
    settings = MasterSettings(**meta["run_settings"])
    start_values = meta["start_values"]
    if scenario is not None:
        _same_scenario(scenario, settings, start_values, path)
    if stop_time is not None:
        settings.stop_time = float(stop_time)
    if workers is not None:
        settings.workers = workers
    every = checkpoint_steps(meta.get("checkpoint_every") or None, settings.step)
    workdir = Path(tempfile.mkdtemp(prefix="hexsim_run_"))
    try:
        if isinstance(system, SystemDescription):
            desc = system
        else:
            if not (system or meta.get("system_file")):
                raise HexsimInputError(str(path), "was run on a system made in Python (no system "
                                       "file): give it, api.resume(path, system=...)")  # fmt: skip
            ssp = Path(system or meta["system_file"])
            if not ssp.is_file():
                raise HexsimInputError(str(ssp), "the run's system file is missing")
            desc = read_ssp(ssp, workdir)
        master = Master(desc, settings, start_values)
        try:
            _same_system(master, meta, path)
            check_serializable(master)
            with h5py.File(path, "r") as f:
                columns = [str(c) for c in f["timeseries"].attrs["columns"]]
            if columns != ["time", *master.records]:
                raise HexsimInputError(str(path), "records other variables than this system would")
            apply = _overrides_applier(master, overrides or {})
            resumed = [*meta.get("resumed_at", []), ckpt.time]
            writer = ResultWriter.reopen(
                path, ckpt.n_rows, {"resumed_at": resumed, **(extra_meta or {})}, chunk_rows
            )

            def resume(m: Master) -> None:
                checkpoints.restore(m, ckpt)
                apply(ckpt.time)
                log.info("resumed from the checkpoint at t = %.6g s of %s", ckpt.time, path)

            keep = int(meta.get("keep_checkpoints", 2))
            outcome = _execute(master, writer, path, progress, every, keep, resume)
        finally:
            master.close()
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    return _finish(outcome, path)


def _same_scenario(scenario: Scenario, settings: MasterSettings, start_values, path) -> None:
    """Refuse ``scenario`` if it would not run the same as the run saved in ``path``."""
    mine = settings_record(settings_for(scenario))
    saved = settings_record(settings)
    problems = [HexsimInputError(k, f"{mine[k]!r} here, {saved[k]!r} in the run")
                for k in saved if k not in SAME_RESULTS and mine.get(k) != saved[k]]  # fmt: skip
    theirs = json.loads(json.dumps(scenario.start_values()))
    for comp in sorted(set(theirs) | set(start_values)):
        a, b = theirs.get(comp, {}), start_values.get(comp, {})
        for var in sorted(set(a) | set(b)):
            if a.get(var) != b.get(var):
                here, there = (repr(x[var]) if var in x else "not set" for x in (a, b))
                said = f"{here} here, {there} in the run"
                problems.append(HexsimInputError(f"{comp}.{var}", said))
    if problems:
        raise HexsimInputErrors(problems, context=f"resume of {path}: a different scenario")


def _same_system(master: Master, meta, path) -> None:
    saved = meta.get("fmu_guids", {})
    mine = master.guids()
    problems = [HexsimInputError(n, "not in the saved system") for n in mine if n not in saved]
    problems += [HexsimInputError(n, "missing from this system") for n in saved if n not in mine]
    problems += [HexsimInputError(f"FMU '{n}'", f"GUID {mine[n]} is not the run's {saved[n]}")
                 for n in mine if n in saved and mine[n] != saved[n]]  # fmt: skip
    if problems:
        raise HexsimInputErrors(problems, context=f"resume of {path}: a different system")


def _overrides_applier(master: Master, overrides: Mapping[str, Any]) -> Callable[[float], None]:
    """Check ``overrides`` ({"comp.var": value}) can change after initialisation (FMI 2.0:
    tunable parameters, and inputs no connection drives); a function setting them at time t."""
    by_name = {i.name: i for i in master.instances}
    driven = {c.end for c in master.system.connections}
    errors, groups = [], {}
    for full, value in overrides.items():
        comp, _, var = str(full).partition(".")
        inst = by_name.get(comp)
        v = inst.variables.get(var) if inst else None
        if v is None:
            errors.append(HexsimInputError(full, "no such variable in the system"))
        elif v.causality == "input" and full in driven:
            errors.append(HexsimInputError(full, "an input driven by a connection: the master "
                                                 "sets it every step"))  # fmt: skip
        elif v.causality == "input" or (v.causality == "parameter" and v.variability == "tunable"):
            groups.setdefault(comp, {})[var] = value
        else:
            errors.append(HexsimInputError(
                full, f"a {v.variability or 'fixed'} {v.causality}: FMI 2.0 allows no change "
                "after initialisation; only tunable parameters and free inputs can differ at a "
                "branch point (run this variant from the start instead)"))  # fmt: skip
    if errors:
        raise HexsimInputErrors(errors, context="branch overrides")

    def apply(t: float) -> None:
        for comp, values in groups.items():
            by_name[comp].set_start_values(t, values)

    return apply


def master_wall(master: Master) -> float:
    """Wall time of a run that stopped early (from the master's start clock)."""
    import time

    start = getattr(master, "_wall0", None)
    return time.perf_counter() - start if start else float("nan")
