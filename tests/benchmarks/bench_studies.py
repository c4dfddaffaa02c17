"""Benchmark of the sweep engine: speed-up of 2 workers over 1, worker memory.

    nice python tests/benchmarks/bench_studies.py [--cases 16] [--periods 3000]

Runs the CPU-bound ``demo`` study (pure-Python RK4 oscillators, GIL-bound, independent cases)
on a LocalCluster with 1 and then 2 worker processes, each into a fresh folder, and prints the
wall times, the speed-up (target >= 1.8x on 2 free cores) and the peak worker RSS (target < 3 GB).
Cluster start-up is outside the timing (a study pays it once, whatever its length). "workers
busy" is the time spent inside cases over n_workers x wall time (engine overhead: 1 - busy); on
a machine shared with other jobs the speed-up falls below 1.8x through CPU contention, not the
engine (each case then runs slower: compare the per-case time of the two runs).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from orchestrator.studies.demo import demo_cases, oscillator_case
from orchestrator.studies.engine import DaskPool, read_meta, run_study


def timed_run(n_workers: int, cases, out: Path) -> tuple[float, float]:
    with DaskPool(n_workers=n_workers) as pool:
        pool.client.wait_for_workers(n_workers)
        t0 = time.perf_counter()
        run = run_study("demo", cases, oscillator_case, out, pool=pool, progress=False)
        wall = time.perf_counter() - t0
    assert not run.failed
    meta = [read_meta(out, c.key) for c in cases]
    rss = max(m["worker_rss_bytes"] for m in meta)
    busy = sum(m["wall_time_s"] for m in meta)  # time the workers spent inside cases
    return wall, rss / 2**20, busy / (n_workers * wall)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--cases", type=int, default=16)
    p.add_argument("--periods", type=int, default=3000)
    a = p.parse_args()
    cases = demo_cases(a.cases, periods=a.periods)
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        t1, m1, e1 = timed_run(1, cases, Path(tmp) / "w1")
        t2, m2, e2 = timed_run(2, cases, Path(tmp) / "w2")
    per_case = t1 / len(cases)
    print(f"{len(cases)} independent CPU-bound cases, {per_case:.2f} s each on one worker")
    print(f"1 worker : {t1:7.2f} s   peak worker RSS {m1:6.0f} MB   workers busy {e1:.0%}")
    print(f"2 workers: {t2:7.2f} s   peak worker RSS {m2:6.0f} MB   workers busy {e2:.0%}")
    print(f"speed-up : {t1 / t2:7.2f} x   (target >= 1.8 x on otherwise idle cores)")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
