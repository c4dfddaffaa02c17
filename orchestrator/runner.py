"""The engine behind ``hexsim run`` and the Python API: scenario -> master -> result file."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from hexsim_common.logs import get_logger
from orchestrator.master import DivergenceError, FmuError, Master, MasterSettings
from orchestrator.results import ResultWriter, check_writable
from orchestrator.scenarios import DEFAULT_SYSTEM, Scenario
from orchestrator.ssp import SystemDescription, read_ssp

log = get_logger("run")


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
) -> RunOutcome:
    """Run ``scenario`` and write ``out``; FMU errors and divergence end it early (returned in
    ``error``), Ctrl-C and SIGTERM too (then re-raised). The file is closed and marked in every
    case. An existing ``out`` that is not a hexsim result is refused unless ``force``."""
    check_writable(out, force)
    workdir = Path(tempfile.mkdtemp(prefix="hexsim_run_"))
    try:
        if isinstance(system, SystemDescription):
            desc = system
        else:
            path = Path(system) if system else resolve_system(scenario, fmus_dir, build)
            desc = read_ssp(path, workdir)
        start_values = scenario.start_values()
        master = Master(desc, settings_for(scenario), start_values, workdir / "run")
        try:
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
            }
            writer = ResultWriter(
                out, master.records, master.units(), master.descriptions(), meta, chunk_rows,
                types=master.record_types,
            )
            error: BaseException | None = None
            log.info(
                "initialising %s; then %g s at h = %g s (%s)",
                ", ".join(c.name for c in desc.components), scenario.duration, scenario.step,
                scenario.algorithm,
            )  # fmt: skip
            try:
                res = master.run(sink=writer.append, progress=progress)
                complete, reason, wall = True, res.stop_reason, res.wall_time_s
            except (FmuError, DivergenceError, KeyboardInterrupt) as exc:
                error = exc
                complete, reason = False, f"{type(exc).__name__}: {exc}"
                wall = float("nan")
            outcome = RunOutcome(
                Path(out),
                complete,
                getattr(master, "end_time", scenario.start),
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
        finally:
            master.close()
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    if isinstance(error, KeyboardInterrupt):
        log.warning("interrupted at t = %.3f s; %s is marked incomplete", outcome.end_time, out)
        raise error
    if error is not None:
        log.error("run stopped: %s", error)
    return outcome


def master_wall(master: Master) -> float:
    """Wall time of a run that stopped early (from the master's start clock)."""
    import time

    start = getattr(master, "_wall0", None)
    return time.perf_counter() - start if start else float("nan")
