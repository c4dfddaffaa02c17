"""How a run is to go (:class:`MasterSettings`) and how it went (:class:`RunResult`)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hexsim_common.errors import HexsimInputError, HexsimInputErrors

ALGORITHMS = ("jacobi", "gauss-seidel")
MAX_STEPS = 10**8  # communication steps of one run (~1 day of wall time at 1 ms a step)
# "auto": parallel only from this many steps (worker_lanes). A worker's start-up costs 0.7-1.2
# CPU-s (interpreter, numpy, fmpy, the FMU's own imports), on the second CPU while the master
# initialises its own FMUs; the hexplatform saves ~30 us a step in Gauss-Seidel (mooring beside
# the turbine) and ~100 us in Jacobi (hydro beside turbine + mooring)
AUTO_WORKERS_MIN_STEPS = 15000


def check_workers(value: Any, field: str = "workers") -> HexsimInputError | None:
    """The problem of a ``workers`` setting ("auto" or an integer >= 0), if any."""
    if value == "auto" or (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
        return None
    return HexsimInputError(field, f'must be "auto" or an integer >= 0, got {value!r}')


def worker_lanes(workers: int | str, n_steps: int, widest_stage: int,
                 algorithm: str = "jacobi") -> int:  # fmt: skip
    """How many processes step FMUs at once (1: all in the master, serial).

    ``workers`` counts these lanes, the master's own process included (0 and 1: serial). No
    more lanes than FMUs in the widest stage of the algorithm are useful. "auto": for Jacobi
    runs of at least ``AUTO_WORKERS_MIN_STEPS`` steps (a worker's start-up must pay for itself),
    as many as the CPUs this process may run on (``os.sched_getaffinity``) that other processes
    leave idle (minus the 1-minute load average), plus the master's: processes that wait for
    each other every step lose more than they gain on CPUs others keep busy. Gauss-Seidel stays
    serial unless asked: its shared stages hold the lighter FMUs (hexplatform: [turbine,
    mooring], where at most the mooring's ~10 % of a step can overlap), which measured slower
    than serial on a shared machine."""
    if workers == "auto":
        if (algorithm != "jacobi" or n_steps < AUTO_WORKERS_MIN_STEPS
                or not hasattr(os, "sched_getaffinity")):  # fmt: skip
            return 1
        cpus = len(os.sched_getaffinity(0))
        idle = cpus - os.getloadavg()[0]
        workers = min(cpus, 1 + max(0, round(idle)))
    return max(1, min(int(workers), widest_stage))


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
    workers: int | str = 1  # processes stepping FMUs at once (worker_lanes); 0/1: serial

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
        bad_workers = check_workers(self.workers)
        if bad_workers is not None:
            errors.append(bad_workers)
        if errors:
            raise HexsimInputErrors(errors, context="run settings")


@dataclass
class RunResult:
    """The end of a run: complete or not and why, the time reached, steps done, wall times."""

    complete: bool
    stop_reason: str
    end_time: float
    n_steps: int
    wall_time_s: float
    fmu_time_s: dict[str, float]
