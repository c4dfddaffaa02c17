"""Turbine benchmarks: cost of one 0.02-s communication step through FMI, and of the table build.

    python tests/benchmarks/bench_turbine.py            # steady + turbulent, built-in and DISCON
    python tests/benchmarks/bench_turbine.py --n 20000  # more steps
    OPENBLAS_NUM_THREADS=1 python tests/benchmarks/bench_turbine.py --init-repeat 5

Prints figures; asserts nothing (target: full step <= 60 us median with the built-in controller).
"Full step" = setReal of the 18 kinematic inputs + doStep(0.02) + getReal of the 15 outputs.
"Init" = instantiate + set the start values + enter/exit initialisation mode (table read,
controller tuning, wind field generation), best of --init-repeat instances.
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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=10000, help="steps per case")
    ap.add_argument("--init-repeat", type=int, default=3, help="instances timed for init")
    a = ap.parse_args()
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
