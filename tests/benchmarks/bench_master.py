"""Master benchmarks: overhead per FMU per step, recording cost, baseline wall time and memory.

    python tests/benchmarks/bench_master.py              # trivial test FMUs (seconds)
    python tests/benchmarks/bench_master.py --baseline   # + the 600-s baseline (needs the FMUs),
                                                         #   serial and with worker processes
    python tests/benchmarks/bench_master.py --parallel   # only the serial/parallel baseline runs

Overhead = (master loop time - time of the same FMI calls in a bare loop) / (steps x FMUs): what
the master adds on top of the FMUs' own fmi2SetReal/fmi2DoStep/fmi2GetReal. Figures go to stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from fmu_packaging.builder import build_fmu  # noqa: E402
from orchestrator.cosim import Master, MasterSettings  # noqa: E402
from orchestrator.cosim.ssp import read_ssp, write_ssp  # noqa: E402
from tests.orchestrator.conftest import FIXTURES, two_oscillators  # noqa: E402


def osc_system(tmp: Path) -> Path:
    mass = build_fmu("osc_mass_fmu", "mass_slave", tmp / "mass.fmu", requirements=(), root=FIXTURES)
    spring = build_fmu(
        "osc_spring_fmu", "spring_slave", tmp / "spring.fmu", requirements=(), root=FIXTURES
    )
    return write_ssp(
        two_oscillators(),
        tmp / "osc.ssp",
        {"resources/mass.fmu": mass, "resources/spring.fmu": spring},
    )


def bare_loop(master: Master, n: int) -> float:
    """The same FMI calls as a master step (the instances' bound set_real, do_step, get_real),
    without the master: seconds for n steps."""
    insts = master.instances
    t0 = time.perf_counter()
    for k in range(n):
        t = k * 0.01
        for i in insts:
            if i.n_in:
                i.set_real()
            i.do_step(t, 0.01)
            if i.n_out:
                i.get_real()
    return time.perf_counter() - t0


def bench_overhead(ssp: Path, n: int = 20000) -> None:
    print(f"== master overhead, 3 trivial pythonfmu FMUs (2 masses + spring), {n} steps")
    for alg in ("jacobi", "gauss-seidel"):
        with tempfile.TemporaryDirectory() as w:
            desc = read_ssp(ssp, w)
            s = MasterSettings(stop_time=n * 0.01, step=0.01, algorithm=alg, record=["*"],
                               workers=1)  # fmt: skip
            with Master(desc, s) as m:
                res = m.run(sink=lambda r: None)
                per = res.wall_time_s / n / 3
                bare = bare_loop(m, n) / n / 3
        print(
            f"  {alg:12s}: {per * 1e6:6.1f} us per FMU per step in total, bare FMI calls "
            f"{bare * 1e6:6.1f} us -> master overhead {(per - bare) * 1e6:5.1f} us per FMU per step"
        )


def bench_recording(ssp: Path, n: int = 20000) -> None:
    from orchestrator.results import ResultWriter

    print(f"== recording cost, {n} steps, all 8 outputs to HDF5 (best of 3)")
    times = {1: float("inf"), 10**9: float("inf")}
    for every in (1, 10**9, 1, 10**9, 1, 10**9):
        with tempfile.TemporaryDirectory() as w:
            desc = read_ssp(ssp, w)
            s = MasterSettings(stop_time=n * 0.01, step=0.01, record_every=every, workers=1)
            with Master(desc, s) as m:
                wr = ResultWriter(Path(w) / "r.h5", m.records, m.units(), m.descriptions(), {})
                res = m.run(sink=wr.append)
                wr.close(True)
                times[every] = min(times[every], res.wall_time_s)
    print(
        f"  every step {times[1]:.3f} s, never {times[10**9]:.3f} s "
        f"-> recording adds {100 * (times[1] / times[10**9] - 1):.1f} %"
    )


def standin_system(tmp: Path) -> Path:
    """Real turbine and mooring FMUs with the rigid-platform stand-in as hydro."""
    from orchestrator import hexplatform as hx

    build_fmu("rigid_platform_fmu", "rigid_slave", tmp / "hydro.fmu", ("numpy",), root=FIXTURES)
    for name in ("turbine", "mooring"):
        hx.build_one(name, tmp / f"{name}.fmu")
    return hx.write_system(tmp)


def bench_baseline(duration: float, system: Path | None = None) -> None:
    label = "stand-in hydro (no waves) + real turbine, mooring" if system else "real FMUs"
    print(f"== baseline-0deg, {duration:g} s at h = 0.02 s, {label} (subprocess)")
    code = f"""
import resource, json, sys
sys.path.insert(0, {str(ROOT)!r})
from orchestrator.runner import run_scenario
from orchestrator.scenarios import load_scenario
system = {str(system) if system else None!r}
for every in (1, 50):
    s = load_scenario("baseline-0deg", duration={duration})
    if system:
        s.waves = None
    s.output_interval = None if every == 1 else every * s.step
    o = run_scenario(s, "/tmp/hexsim_bench_baseline.h5", system=system)
    print(json.dumps({{"every": every, "wall": o.wall_time_s, "fmu": o.fmu_time_s,
                      "init": o.fmu_init_s,
                      "complete": o.complete, "rss_MB":
                      resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}}))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    if out.returncode:
        print("  failed:", out.stderr.strip().splitlines()[-3:])
        return
    runs = [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]
    for r in runs:
        split = ", ".join(f"{k} {v:.2f} s + init {r['init'][k]:.2f} s" for k, v in r["fmu"].items())
        master = r["wall"] - sum(r["fmu"].values()) - sum(r["init"].values())
        print(
            f"  record every {r['every']:3d} step(s): wall {r['wall']:.2f} s "
            f"({duration / r['wall']:.0f}x real time; {split}; master {master:.2f} s), "
            f"complete={r['complete']}, peak RSS {r['rss_MB']:.0f} MB"
        )
    if len(runs) == 2:
        stepping = [r["wall"] - sum(r["init"].values()) for r in runs]
        print(
            f"  stepping (wall - initialisation) {stepping[0]:.2f} s recording every step, "
            f"{stepping[1]:.2f} s every 50th: recording adds "
            f"{100 * (stepping[0] / stepping[1] - 1):.1f} %"
        )


def bench_worker_roundtrip(ssp: Path, n: int = 5000) -> None:
    """Latency of the master-worker channel: an empty call, and one step of a trivial FMU in a
    worker (start_step + finish_step) minus the time the worker spent in the step."""
    print(f"== worker round trip, trivial FMU (mass of the oscillators), {n} steps, best of 3")
    with tempfile.TemporaryDirectory() as w:
        desc = read_ssp(ssp, w)
        s = MasterSettings(stop_time=1.0, step=0.01, algorithm="jacobi", workers=2)
        with Master(desc, s) as m:
            m.initialize()
            r = next(i for i in m.instances if i.remote)
            ping, step, inside = [], [], []
            for _ in range(3):
                c0 = time.perf_counter()
                for _ in range(n):
                    r.worker.call(-1, r.name, 0.0, "ping")
                ping.append((time.perf_counter() - c0) / n)
                r.time_s = 0.0
                c0 = time.perf_counter()
                for k in range(n):
                    r.start_step(m.y, k * 0.01, 1, 0.01, (k + 1) * 0.01)
                    r.finish_step(k * 0.01)
                step.append((time.perf_counter() - c0) / n)
                inside.append(r.time_s / n)
    k = int(np.argmin(step))
    print(f"  empty call {min(ping) * 1e6:.1f} us; step {step[k] * 1e6:.1f} us of which "
          f"{inside[k] * 1e6:.1f} us in the worker -> channel {(step[k] - inside[k]) * 1e6:.1f} us"
          f" per step (load average {os.getloadavg()[0]:.2f})")  # fmt: skip


def bench_parallel(duration: float, repeats: int = 1) -> None:
    """``hexsim run baseline-0deg`` (Gauss-Seidel) and its Jacobi copy, serial (workers 1) and
    with worker processes, alternating, each in a fresh process (start-up included in wall)."""
    print(f"== baseline-0deg {duration:g} s at h = 0.02 s: serial vs worker processes "
          f"(fresh process per run; {len(os.sched_getaffinity(0))} CPUs)")  # fmt: skip
    code = f"""
import json, sys, time
c0 = time.perf_counter()
sys.path.insert(0, {str(ROOT)!r})
from orchestrator.runner import run_scenario
from orchestrator.scenarios import load_scenario
s = load_scenario("baseline-0deg", duration={duration})
s.algorithm = sys.argv[1]
o = run_scenario(s, "/tmp/hexsim_bench_parallel.h5", workers=int(sys.argv[2]))
print(json.dumps({{"wall": o.wall_time_s, "process": time.perf_counter() - c0,
                  "init": sum(o.fmu_init_s.values()), "complete": o.complete}}))
"""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    cases = [("gauss-seidel", 1), ("gauss-seidel", 2), ("jacobi", 1), ("jacobi", 2),
             ("jacobi", 3)]  # fmt: skip
    for _ in range(repeats):
        for alg, workers in cases:
            load = os.getloadavg()[0]
            out = subprocess.run([sys.executable, "-c", code, alg, str(workers)],
                                 capture_output=True, text=True, env=env, check=False)  # fmt: skip
            if out.returncode:
                print("  failed:", out.stderr.strip().splitlines()[-3:])
                continue
            r = json.loads(out.stdout.strip().splitlines()[-1])
            print(f"  {alg:12s} workers {workers}: run wall {r['wall']:6.2f} s "
                  f"({duration / r['wall']:5.1f}x real time; FMU initialisation {r['init']:.2f} s),"
                  f" whole process {r['process']:6.2f} s, complete={r['complete']} "
                  f"(load average before {load:.2f})")  # fmt: skip


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--baseline", action="store_true", help="also time the baseline scenario")
    p.add_argument(
        "--standin",
        action="store_true",
        help="also time it with the rigid stand-in hydro FMU (no waves)",
    )
    p.add_argument("--parallel", action="store_true",
                   help="only the worker round trip and the serial/parallel baseline runs")
    p.add_argument("--repeats", type=int, default=1, help="rounds of the parallel runs")
    p.add_argument("--duration", type=float, default=600.0)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        ssp = osc_system(Path(tmp))
        bench_worker_roundtrip(ssp)
        if args.parallel:
            bench_parallel(args.duration, args.repeats)
            return
        bench_overhead(ssp)
        bench_recording(ssp)
        if args.standin:
            sub = Path(tmp) / "standin"
            sub.mkdir()
            bench_baseline(args.duration, standin_system(sub))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"  peak RSS of this process {rss:.0f} MB")
    if args.baseline:
        bench_baseline(args.duration)
        bench_parallel(args.duration, args.repeats)


if __name__ == "__main__":
    main()
