"""Master benchmarks: overhead per FMU per step, recording cost, baseline wall time and memory.

    python tests/benchmarks/bench_master.py              # trivial test FMUs (seconds)
    python tests/benchmarks/bench_master.py --baseline   # + the 600-s baseline (needs the FMUs)

Overhead = (master loop time - time of the same FMI calls in a bare loop) / (steps x FMUs): what
the master adds on top of the FMUs' own fmi2SetReal/fmi2DoStep/fmi2GetReal. Figures go to stdout.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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
            s = MasterSettings(stop_time=n * 0.01, step=0.01, algorithm=alg, record=["*"])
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
            s = MasterSettings(stop_time=n * 0.01, step=0.01, record_every=every)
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
    import json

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


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--baseline", action="store_true", help="also time the baseline scenario")
    p.add_argument(
        "--standin",
        action="store_true",
        help="also time it with the rigid stand-in hydro FMU (no waves)",
    )
    p.add_argument("--duration", type=float, default=600.0)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        ssp = osc_system(Path(tmp))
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


if __name__ == "__main__":
    main()
