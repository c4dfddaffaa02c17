"""A fixed-step FMI run of one FMU through FMPy's low-level API (state get/set/serialise).

Also a command for a fresh process: ``python -m tests.runtime.fmi_run CASE FMU STATE T0 N OUT``
deserialises ``STATE`` into a new instance of ``FMU``, steps N times from T0 and saves the
outputs to ``OUT`` (.npy).
"""

from __future__ import annotations

import math
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

H = 0.02  # communication step
MESSAGES: list[str] = []  # every FMU message of Run instances in this process


def _collect(env, instance, status, category, message) -> None:
    MESSAGES.append(message.decode(errors="replace"))


def _callbacks():
    """FMI callbacks whose logger lives as long as the process. FMPy's logger proxy keeps the
    last logger given to any instance in one global slot (and leaves it alone for a struct that
    already holds the proxy): a logger freed after an earlier ``simulate_fmu(logger=...)`` would
    be called by later messages. So each instance gets a fresh struct with our lasting logger."""
    from ctypes import byref

    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
    )
    from fmpy.logging import addLoggerProxy

    if not _KEEP:
        _KEEP.append(fmi2CallbackLoggerTYPE(_collect))
        _KEEP.append(fmi2CallbackAllocateMemoryTYPE(calloc))
        _KEEP.append(fmi2CallbackFreeMemoryTYPE(free))
    cb = fmi2CallbackFunctions()
    cb.logger, cb.allocateMemory, cb.freeMemory = _KEEP[:3]
    addLoggerProxy(byref(cb))  # points the global proxy at our logger
    _KEEP.append(cb)
    return cb


_KEEP: list = []  # the logger, allocators and every callbacks struct handed out


def _pose(t: float) -> list[float]:
    """A platform motion for FMUs with pose/velocity inputs (so their state moves)."""
    w = 2 * math.pi / 9.0
    a = [2.0, 0.5, 0.3, 0.02, 0.04, 0.01]
    return [ai * math.sin(w * t + k) for k, ai in enumerate(a)] + [
        ai * w * math.cos(w * t + k) for k, ai in enumerate(a)
    ]


@dataclass(frozen=True)
class Case:
    """Start values, which inputs follow :func:`_pose`, and the outputs compared."""

    start: dict[str, float | int | str]
    pose_inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] | None = None  # None: every Real output
    extra: dict[str, float] = field(default_factory=dict)  # constant Real inputs


POSE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz")
CASES = {
    # JONSWAP waves (phasors, excitation series) and radiation memory
    "hydro": Case({"wave_kind": 2, "wave_height": 3.0, "wave_period": 9.0, "ramp_time": 2.0},
                  extra={"moor_Fz": -1.0e6}),  # fmt: skip
    # turbulent wind (field position), controller integrators and filters, moving platform
    "turbine": Case({"wind_kind": 1, "wind_speed": 13.0, "turbulence_intensity": 0.12,
                     "wind_duration": 120.0}, pose_inputs=POSE_NAMES),  # fmt: skip
    # table interpolation with linear damping on a moving platform
    "mooring": Case({"damping_x": 1.0e5, "damping_pitch": 1.0e8}, pose_inputs=POSE_NAMES),
    # MoorDyn lines (their nodes' positions and velocities) on a moving platform
    "mooring_moordyn": Case({}, pose_inputs=POSE_NAMES),
}


class Run:
    """One instance of an FMU, stepped at H with the case's inputs."""

    def __init__(self, fmu: str | Path, case: Case, unzipdir: str | None = None, init=True):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(fmu))
        self.tmp = None
        if unzipdir is None:
            self.tmp = unzipdir = tempfile.mkdtemp(prefix="fmi_run_")
            extract(str(fmu), unzipdir)
        self.vr = {v.name: v for v in self.md.modelVariables}
        self.case = case
        names = case.outputs or [v.name for v in self.md.modelVariables
                                 if v.causality == "output" and v.type == "Real"]  # fmt: skip
        self.out_vr = [self.vr[n].valueReference for n in names]
        self.pose_vr = [self.vr[n].valueReference for n in case.pose_inputs]
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName="run")  # fmt: skip
        self.fmu.instantiate(loggingOn=False, callbacks=_callbacks())
        self.fmu.setupExperiment(startTime=0.0)
        for name, value in case.start.items():
            v = self.vr[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean([v.valueReference], [bool(value)])
            else:
                self.fmu.setString([v.valueReference], [str(value)])
        for name, value in case.extra.items():
            self.fmu.setReal([self.vr[name].valueReference], [value])
        self.t = 0.0
        if init:
            self._inputs(0.0)
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()

    def _inputs(self, t: float) -> None:
        if self.pose_vr:
            self.fmu.setReal(self.pose_vr, _pose(t))

    def step(self, n: int) -> np.ndarray:
        """n steps from the current time: the outputs after each (n x outputs)."""
        out = np.empty((n, len(self.out_vr)))
        for k in range(n):
            self._inputs(self.t)
            self.fmu.doStep(self.t, H)
            self.t = round((self.t + H) / H) * H  # the same communication points every run
            out[k] = self.fmu.getReal(self.out_vr)
        return out

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        if self.tmp:
            shutil.rmtree(self.tmp, ignore_errors=True)


def main(argv: list[str]) -> int:
    case, fmu, state, t0, n, out = argv
    run = Run(fmu, CASES[case], init=False)  # a fresh instance: parameters come from the state
    st = run.fmu.deserializeFMUState(Path(state).read_bytes())
    run.fmu.setFMUState(st)
    run.fmu.freeFMUState(st)
    run.t = float(t0)
    np.save(out, run.step(int(n)))
    run.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
