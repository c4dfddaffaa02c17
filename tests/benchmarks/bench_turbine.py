"""Turbine benchmarks: cost of one 0.02-s communication step through FMI, and of the table build.

    python tests/benchmarks/bench_turbine.py            # steady + turbulent, built-in and DISCON
    python tests/benchmarks/bench_turbine.py --n 20000  # more steps
    OPENBLAS_NUM_THREADS=1 python tests/benchmarks/bench_turbine.py --init-repeat 5
    python tests/benchmarks/bench_turbine.py --slave-only --before /tmp/main  # before/after

Prints figures; asserts nothing (target: full step <= 60 us median with the built-in controller).
"Full step" = setReal of the 18 kinematic inputs + doStep(0.02) + getReal of the 15 outputs.
"Init" = instantiate + set the start values + enter/exit initialisation mode (table read,
controller tuning, wind field generation), best of --init-repeat instances.

"Slave step" (always printed; ``--slave-only``: nothing else): the slave of the baseline's turbine
(turbulent 11.35 m/s, TI 0.174, seed 1) called in-process without FMI, its ``do_step`` and its
model's ``Turbine.step`` timed: medians of model, slave code (do_step - model) and do_step, and
the 10th percentile of do_step's thread CPU time (the least disturbed by a busy machine); each in
its own child process. ``--before TREE``: the same in a source tree of an earlier version (e.g.
``git archive main | tar -x -C /tmp/main``), alternating with this one ``--rounds`` times.
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

INPUTS = "x y z roll pitch yaw vx vy vz wx wy wz ax ay az alphax alphay alphaz".split()
OUTPUTS = (
    "Fx Fy Fz Mx My Mz rotor_speed gen_torque blade_pitch power_elec thrust wind_hub "
    "wind_rotor_effective tower_base_moment tower_base_stress"
).split()


def _start(md, unzipped: str, start: dict, name: str):
    """An initialised FMU2Slave with the start values ``start``."""
    from fmpy.fmi2 import FMU2Slave

    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for k, v in start.items():
        if isinstance(v, str):
            fmu.setString([vr[k]], [v])
        elif isinstance(v, int):
            fmu.setInteger([vr[k]], [v])
        else:
            fmu.setReal([vr[k]], [v])
    fmu.exitInitializationMode()
    return fmu


def bench_fmi(fmu_path: str, start: dict, n: int, init_repeat: int = 3) -> tuple[float, ...]:
    """(init [s], median doStep [us], median and mean full step [us]) with a small platform
    motion as input; init is the best of ``init_repeat`` instances."""
    from fmpy import extract, read_model_description

    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(fmu_path)
    inits = []
    for r in range(max(1, init_repeat)):
        t0 = time.perf_counter()
        fmu = _start(md, unzipped, start, f"bench{r}")
        inits.append(time.perf_counter() - t0)
        if r < init_repeat - 1:
            fmu.terminate()
            fmu.freeInstance()
    vin = [vr[k] for k in INPUTS]
    vout = [vr[k] for k in OUTPUTS]
    h = 0.02
    step, full = [], []
    for k in range(n):
        t = k * h
        th = 0.03 * math.sin(0.25 * t)
        u = [1.0 * math.sin(0.05 * t), 0, 0, 0, th, 0, 0.05, 0, 0, 0, 0.0075 * math.cos(0.25 * t)]
        u += [0.0] * 7
        t0 = time.perf_counter_ns()
        fmu.setReal(vin, u)
        t1 = time.perf_counter_ns()
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t2 = time.perf_counter_ns()
        fmu.getReal(vout)
        t3 = time.perf_counter_ns()
        step.append(t2 - t1)
        full.append(t3 - t0)
    fmu.terminate()
    fmu.freeInstance()
    return (
        min(inits),
        statistics.median(step) / 1e3,
        statistics.median(full) / 1e3,
        statistics.fmean(full) / 1e3,
    )


_SLAVE_CHILD = """
import json, math, statistics, sys, time
sys.path.insert(0, {root!r})
from turbine_fmu.turbine_slave import HexsimTurbine
s = HexsimTurbine(instance_name="bench", resources="", visible=False, logger=None)
s.wind_kind, s.wind_speed, s.turbulence_intensity, s.wind_seed = 1, 11.35, 0.174, 1
assert s.exit_initialization_mode(), s.last_error
m, pc, tt, n = s.model, time.perf_counter_ns, time.thread_time_ns, {n!r}
step, inner = m.step, []

def timed(dt):
    t0 = pc()
    step(dt)
    inner.append(pc() - t0)

m.step = timed
outer, cpu, h = [], [], 0.02
for k in range(n):
    t = k * h
    s._in[:] = [math.sin(0.05 * t), 0.1 * math.sin(0.07 * t), 0.05 * math.sin(0.3 * t),
                0.002 * math.sin(0.4 * t), 0.03 * math.sin(0.25 * t), 0.001 * math.sin(0.1 * t),
                0.05, 0.01, 0.003, 0.0008 * math.cos(0.4 * t), 0.0075 * math.cos(0.25 * t),
                1e-4, 0.01 * math.sin(0.3 * t), 1e-3, 2e-3, 3e-4, -2e-3 * math.sin(0.25 * t), 1e-5]
    c0, t0 = tt(), pc()
    ok = s.do_step(t, h)
    outer.append(pc() - t0)
    cpu.append(tt() - c0)
    assert ok, s.last_error
med = statistics.median
print(json.dumps({{"model": med(inner) / 1e3, "do_step": med(outer) / 1e3,
                  "slave": med([a - b for a, b in zip(outer, inner)]) / 1e3,
                  "cpu_p10": sorted(cpu)[n // 10] / 1e3}}))
"""


def slave_step(tree: Path, n: int) -> dict[str, float]:
    """Per-step figures [us] of the turbine slave of the source tree ``tree`` (child process)."""
    import json
    import subprocess
    import sys

    code = _SLAVE_CHILD.format(root=str(tree), n=n)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tree)
    if p.returncode != 0:
        raise RuntimeError(f"slave step in {tree} failed:\n{p.stderr[-2000:]}")
    return json.loads(p.stdout.splitlines()[-1])


def bench_slave(n: int, before: Path | None, rounds: int) -> None:
    """Print the slave step figures, alternating with ``before`` if given."""
    root = Path(__file__).resolve().parents[2]
    trees = {"before": before, "now": root} if before else {"now": root}
    runs: dict[str, list[dict[str, float]]] = {k: [] for k in trees}
    print(f"slave step (baseline turbulent wind, in-process, no FMI), {n} steps, us per step:")
    for r in range(rounds if before else 1):
        for label, tree in trees.items():
            f = slave_step(tree, n)
            runs[label].append(f)
            print(f"  round {r + 1} {label:6s}: model {f['model']:6.2f}, slave code "
                  f"{f['slave']:5.2f}, do_step {f['do_step']:6.2f} (median); do_step CPU p10 "
                  f"{f['cpu_p10']:6.2f}")  # fmt: skip
    if before:
        med = statistics.median
        keys = ("model", "slave", "do_step", "cpu_p10")
        b, a = ({k: med(x[k] for x in runs[lab]) for k in keys} for lab in ("before", "now"))
        print("  median of rounds, before -> now: " + ", ".join(
            f"{k} {b[k]:.2f} -> {a[k]:.2f} ({a[k] / b[k]:.2f}x)" for k in keys))  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=10000, help="steps per case")
    ap.add_argument("--init-repeat", type=int, default=3, help="instances timed for init")
    ap.add_argument("--slave-only", action="store_true", help="only the slave step figures")
    ap.add_argument("--before", type=Path, help="source tree of an earlier version to compare")
    ap.add_argument("--rounds", type=int, default=3, help="alternations with --before")
    a = ap.parse_args()
    bench_slave(a.n, a.before, a.rounds)
    if a.slave_only:
        return
    from turbine_fmu.build import build_turbine_fmu
    from turbine_fmu.discon import rosco_library
    from turbine_fmu.make_tables import make_tables

    t0 = time.perf_counter()
    make_tables()
    print(f"table generation (61 TSR x 81 pitch BEM): {time.perf_counter() - t0:.2f} s")
    with tempfile.TemporaryDirectory() as tmp:
        fmu = str(build_turbine_fmu(Path(tmp) / "turbine.fmu"))
        cases = {
            "built-in, steady 11.4 m/s": {"wind_speed": 11.4},
            "built-in, turbulent 11.35 m/s TI 0.174 (baseline)": {
                "wind_kind": 1,
                "wind_speed": 11.35,
                "turbulence_intensity": 0.174,
                "wind_seed": 1,
            },
            "built-in, turbulent 11.4 m/s TI 0.1": {
                "wind_kind": 1,
                "wind_speed": 11.4,
                "turbulence_intensity": 0.1,
                "wind_duration": 600.0,
            },
        }
        lib = rosco_library()
        if lib is not None:
            import rosco

            infile = Path(rosco.__file__).parent.parent / "Examples/Test_Cases/NREL-5MW/DISCON.IN"
            cases["DISCON (ROSCO libdiscon.so), steady 11.4 m/s"] = {
                "wind_speed": 11.4,
                "controller_kind": 1,
                "discon_library": str(lib),
                "discon_infile": str(infile),
            }
        for name, start in cases.items():
            init, step, full, mean = bench_fmi(fmu, start, a.n, a.init_repeat)
            print(
                f"{name:50s} init {init:5.2f} s   doStep {step:5.1f} us   "
                f"full step {full:5.1f} us (median), {mean:5.1f} us (mean)"
            )


if __name__ == "__main__":
    main()
