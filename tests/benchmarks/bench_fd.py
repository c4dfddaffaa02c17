"""Fast mode's cost: one design evaluated in the frequency domain (hydro database and MoorPy
system cached in memory after the first call), as a ratio to the 600-s run it stands for.

    OPENBLAS_NUM_THREADS=1 python tests/benchmarks/bench_fd.py [SCENARIO] [--repeat N]
        [--codesign N [--workers W]]

``--codesign N``: N co-design evaluations (fastmode.codesign.evaluate_design, the study's case)
in one process, or on W Dask worker processes; the projected time of 10,000 designs.
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    from fastmode.api import evaluate

    p = argparse.ArgumentParser()
    p.add_argument("scenario", nargs="?", default="baseline-0deg")
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--codesign", type=int, default=0)
    p.add_argument("--workers", type=int, default=1)
    a = p.parse_args()
    t0 = time.perf_counter()
    r = evaluate(a.scenario)
    first = time.perf_counter() - t0
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        r = evaluate(a.scenario)
        times.append(time.perf_counter() - t0)
    best = min(times)
    dur = r.summary["duration_s"]
    print(f"fast mode {a.scenario}: first call {first:.2f} s (reads the database, builds MoorPy)")
    print(f"  evaluation with caches: best {best * 1e3:.0f} ms, median "
          f"{sorted(times)[len(times) // 2] * 1e3:.0f} ms of {a.repeat}")  # fmt: skip
    print(f"  {dur / best:.0f}x faster than real time over the {dur:.0f}-s run it stands for")
    print(f"  drag iterations {r.summary['drag_iterations']}, {r.solution.omega.size} frequencies")
    if a.codesign:
        from fastmode.codesign import main as codesign

        t0 = time.perf_counter()
        codesign(["--n", str(a.codesign), "--workers", str(a.workers), "--scenario", a.scenario,
                  "--out", "results/bench-co-design"])  # fmt: skip
        wall = time.perf_counter() - t0
        print(f"  co-design: {a.codesign} designs in {wall:.1f} s on {a.workers} process(es): "
              f"10,000 designs ~ {wall / a.codesign * 1e4 / 60:.0f} min")  # fmt: skip


if __name__ == "__main__":
    main()
