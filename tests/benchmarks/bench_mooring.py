"""Mooring benchmarks: FMI step cost, interpolation cost, accuracy, MoorPy cost, table generation.

    python tests/benchmarks/bench_mooring.py            # quick (pose table timed on 9/169 grid)
    python tests/benchmarks/bench_mooring.py --full     # also time the full 6-D pose table
    python tests/benchmarks/bench_mooring.py --step     # FMI step and interpolation only
    python tests/benchmarks/bench_mooring.py --accuracy [--table FILE]  # vs MoorPy, envelope

Prints figures; asserts nothing (targets: step <= 30 us median, interpolation <= 10 us, table
loads within 2 % of the load range of MoorPy in the operating envelope). ``--table`` replaces
the shipped table (e.g. a former 6-D one) for --step and --accuracy.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from mooring_fmu.accuracy import ENVELOPE, OUTPUTS, envelope_poses, errors_vs_moorpy
from mooring_fmu.build import build_mooring_fmu
from mooring_fmu.interp import table_interpolator
from mooring_fmu.line_table import LineTable, generate_line_table
from mooring_fmu.lines import MooringSystem, calibrated_hexagon_spec
from mooring_fmu.table import DEFAULT_TABLE, GridSpec, generate_table, load_table, pose_table

INPUTS = ("x", "y", "z", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz")


def bench_fmi(fmu_path: str, n: int = 5000) -> tuple[float, float]:
    """Median doStep alone and median full step (setReal inputs + doStep + getReal outputs) [us]."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(fmu_path)
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzip,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="bench",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vin = [vr[k] for k in INPUTS]
    vout = [vr[k] for k in OUTPUTS]
    rng = np.random.default_rng(0)
    poses = rng.uniform(-1, 1, (n, 12)) * [20, 20, 5, 0.1, 0.1, 0.1, 1, 1, 1, 0.1, 0.1, 0.1]
    h = 0.02
    step_ns, full_ns = [], []
    for k in range(n):
        t0 = time.perf_counter_ns()
        fmu.setReal(vin, poses[k].tolist())
        t1 = time.perf_counter_ns()
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        t2 = time.perf_counter_ns()
        fmu.getReal(vout)
        t3 = time.perf_counter_ns()
        step_ns.append(t2 - t1)
        full_ns.append(t3 - t0)
    fmu.terminate()
    fmu.freeInstance()
    return statistics.median(step_ns) / 1e3, statistics.median(full_ns) / 1e3


def bench_interp(table, n: int = 20000) -> float:
    """Median cost of one interpolation call at poses in the operating envelope [us]."""
    interp = table_interpolator(table)
    h = np.array(ENVELOPE)
    poses = np.random.default_rng(1).uniform(-h, h, (n, 6)).tolist()
    ns = []
    for p in poses:
        t0 = time.perf_counter_ns()
        interp(p)
        ns.append(time.perf_counter_ns() - t0)
    return statistics.median(ns) / 1e3


def bench_moorpy(spec, n: int = 500) -> float:
    ms = MooringSystem(spec)
    grid = GridSpec()
    lo = -np.array(grid.half_range)
    poses = np.random.default_rng(2).uniform(lo, -lo, (n, 6))
    t0 = time.perf_counter()
    for p in poses:
        ms.solve(p)
    return (time.perf_counter() - t0) / n * 1e3


def bench_moordyn(spec, n: int = 250) -> float | None:
    """MoorDyn (dynamic FMU's model) cost per 0.02 s step, moving platform [us]."""
    try:
        from mooring_fmu.moordyn_model import MoorDynMooring
    except ImportError:
        return None
    md = MoorDynMooring(spec)
    h = 0.02
    t0 = time.perf_counter()
    for k in range(n):
        t = k * h
        x = 2.0 * np.sin(0.3 * t)
        md.step([x, 0, 0, 0, 0, 0], [0.6 * np.cos(0.3 * t), 0, 0, 0, 0, 0], t, h)
    cost = (time.perf_counter() - t0) / n * 1e6
    md.close()
    return cost


def print_accuracy(table, spec) -> None:
    """Max and RMS error per output against MoorPy at 200 envelope poses [% of range]."""
    worst, rms, clamped = errors_vs_moorpy(table_interpolator(table), spec, envelope_poses())
    print("error vs MoorPy at 200 random envelope poses, % of MoorPy's range per output")
    print("          " + " ".join(f"{n:>9s}" for n in OUTPUTS))
    print("max  %    " + " ".join(f"{100 * e:9.3f}" for e in worst))
    print("rms  %    " + " ".join(f"{100 * e:9.3f}" for e in rms))
    print(f"poses clamped by the table: {clamped}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="time the full 6-D pose table (minutes)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--step", action="store_true", help="FMI step and interpolation only")
    ap.add_argument("--accuracy", action="store_true", help="table vs MoorPy only")
    ap.add_argument("--table", default=str(DEFAULT_TABLE), help="table file (default: shipped)")
    ap.add_argument("--repeat", type=int, default=3, help="best of N for the step figures")
    args = ap.parse_args()
    spec = calibrated_hexagon_spec()
    path = Path(args.table)
    table = load_table(path)
    is_lines = isinstance(table, LineTable)
    kind = f"line table {table.hf.shape}" if is_lines else f"6-D pose table {table.shape}"
    print(f"table {path.name}: {kind}, {path.stat().st_size / 1e6:.2f} MB")
    if args.accuracy:
        print_accuracy(table, spec)
        return
    with tempfile.TemporaryDirectory() as tmp:
        given = None if path == DEFAULT_TABLE else path
        fmu = str(build_mooring_fmu(Path(tmp) / "mooring.fmu", given))
        runs = [bench_fmi(fmu) for _ in range(args.repeat)]
    step_us, full_us = min(r[0] for r in runs), min(r[1] for r in runs)
    interp_us = min(bench_interp(table) for _ in range(args.repeat))
    print(f"(best of {args.repeat} medians)")
    print(f"FMI doStep median:                         {step_us:8.1f} us")
    print(f"FMI setReal(12) + doStep + getReal(9):     {full_us:8.1f} us")
    print(f"interpolation alone, median per call:      {interp_us:8.1f} us")
    if is_lines:  # the same loads as a 6-D pose table on the former default grid
        pose_us = min(bench_interp(pose_table(table)) for _ in range(args.repeat))
        print(f"  6-D multilinear, {GridSpec().size} poses:     {pose_us:8.1f} us"
              f"  (line table / 6-D: {interp_us / pose_us:.2f})")  # fmt: skip
    if args.step:
        return
    per_pose = bench_moorpy(spec)
    print(f"MoorPy direct solve, per pose:             {per_pose:8.2f} ms")
    md = bench_moordyn(spec)
    if md is not None:
        print(f"MoorDyn step (h = 0.02 s, dtM = 0.5 ms):     {md:8.0f} us")
    t0 = time.perf_counter()
    lines = generate_line_table(spec)
    print(f"line table generation: {time.perf_counter() - t0:.1f} s for {lines.hf.size} solves")
    grid = GridSpec()
    if args.full:
        sub = grid
    else:  # a 3 x 3 surge-sway slice of the default grid, all other axes at full resolution
        sub = GridSpec(grid.half_range, (3, 3, *grid.counts[2:]), grid.horizontal_power)
    t0 = time.perf_counter()
    generate_table(spec, sub, workers=args.workers)
    dt = time.perf_counter() - t0
    full_est = dt * grid.size / sub.size
    what = "measured" if args.full else f"estimated from {sub.size} poses"
    print(f"pose table generation, {args.workers} workers: {dt:.1f} s for {sub.size} poses")
    print(f"6-D pose table ({grid.size} poses), {what}: {full_est / 60:.1f} min")


if __name__ == "__main__":
    main()
