"""Checkpoint benchmarks on the real system (baseline-0deg: JONSWAP waves, turbulent wind).

    python tests/benchmarks/bench_checkpoint.py                       # 60-s warm-up, 3 x 20 s
    python tests/benchmarks/bench_checkpoint.py --warmup 300 --after 100 --variants 3 --every 100

1. Branching: ``variants`` runs of warm-up + ``after`` seconds from the start, against one
   warm-up run checkpointed at its end and ``variants`` :func:`orchestrator.api.branch` calls of
   ``after`` seconds each (CPU time of each way, their ratio, and whether the branches' rows
   equal the from-start run's bit for bit -- they must, the FMUs' parameters being fixed).
2. Cost of checkpointing: one run of warm-up + after seconds without checkpoints and with one
   every ``--every`` s (CPU-time ratio, milliseconds per checkpoint, file sizes).
All figures are CPU seconds of this one process, measured one after the other; to stdout.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from orchestrator import api  # noqa: E402
from orchestrator import hexplatform as hx  # noqa: E402
from orchestrator.results import ResultWriter  # noqa: E402
from orchestrator.runner import run_scenario  # noqa: E402
from orchestrator.scenarios import load_scenario  # noqa: E402


def rows(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path, "r") as f:
        return {k: f["timeseries"][k][()] for k in f["timeseries"]}


def timed(fn):
    """fn's result and the CPU time [s] this process spent in it (the machine may be shared:
    CPU time is less disturbed by other processes than wall time)."""
    t0 = time.process_time()
    out = fn()
    return out, time.process_time() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--warmup", type=float, default=60.0, help="common warm-up [s]")
    ap.add_argument("--after", type=float, default=20.0, help="each variant after it [s]")
    ap.add_argument("--variants", type=int, default=3)
    ap.add_argument("--every", type=float, default=5.0, help="checkpoint interval of part 2 [s]")
    ap.add_argument("--repeat", type=int, default=2, help="alternated repeats of part 1")
    args = ap.parse_args()
    ssp = hx.ensure_built(hx.default_fmus_dir())
    total = args.warmup + args.after
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)

        def scen(duration):
            return load_scenario("baseline-0deg", duration=duration)

        # 1. branching (the two ways alternated --repeat times; the fastest run of each kind kept)
        warm = d / "warm.h5"
        full_runs, warm_runs, branch_runs = [], [], []
        for _ in range(args.repeat):
            for k in range(args.variants):
                res, t = timed(lambda k=k: run_scenario(scen(total), d / f"full{k}.h5",
                                                        system=ssp))  # fmt: skip
                assert res.complete
                full_runs.append(t)
            res, t = timed(lambda: run_scenario(scen(args.warmup), warm, system=ssp,
                                                checkpoint_every=args.warmup))  # fmt: skip
            assert res.complete
            warm_runs.append(t)
            for k in range(args.variants):
                b, t = timed(lambda k=k: api.branch(warm, out=d / f"branch{k}.h5",
                                                    duration=args.after, force=True))  # fmt: skip
                assert b.complete
                branch_runs.append(t)
        init = sum(b.outcome.fmu_init_s.values())
        n = args.variants
        t_full = n * min(full_runs)
        t_branch = min(warm_runs) + n * min(branch_runs)
        ref = rows(d / "full0.h5")
        same = all(
            all(np.array_equal(v, ref[name]) for name, v in rows(d / f"branch{k}.h5").items())
            for k in range(n)
        )
        print(f"branching: {n} variants of {args.warmup:g} s warm-up + {args.after:g} s "
              f"(h = {scen(1.0).step:g} s; fastest of {args.repeat} repeats)")  # fmt: skip
        print(f"  from the start            {t_full:8.2f} s CPU ({n} x {min(full_runs):.2f} s)")
        print(f"  warm-up once + branches   {t_branch:8.2f} s CPU ({min(warm_runs):.2f} s + "
              f"{n} x {min(branch_runs):.2f} s; FMU initialisation {init:.2f} s a branch)")
        print(f"  ratio                     {t_full / t_branch:8.2f} x")
        ideal = n * total / (args.warmup + n * args.after)
        print(f"  (simulated-time ratio     {ideal:8.2f} x; the rest: each run's initialisation)")
        print(f"  branch rows == from-start rows, bit for bit: {same}")

        # 2. cost of checkpointing
        _, t_plain = timed(lambda: run_scenario(scen(total), d / "plain.h5", system=ssp))
        out = d / "ckpt.h5"
        spent = []
        write = ResultWriter.write_checkpoint

        def timed_write(self, *a, **k):
            t0 = time.process_time()
            try:
                return write(self, *a, **k)
            finally:
                spent.append(time.process_time() - t0)

        ResultWriter.write_checkpoint = timed_write
        _, t_ckpt = timed(lambda: run_scenario(scen(total), out, system=ssp,
                                               checkpoint_every=args.every))  # fmt: skip
        ResultWriter.write_checkpoint = write
        n_ckpt = len(spent)
        with h5py.File(out, "r") as f:
            g = f["checkpoints"][str(f["checkpoints"].attrs["latest"])]
            state_bytes = {k: g[k].size for k in g}
        print(f"checkpointing: {total:g} s, one every {args.every:g} s ({n_ckpt} checkpoints)")
        ratio = t_ckpt / t_plain
        print(f"  without {t_plain:7.2f} s, with {t_ckpt:7.2f} s CPU: ratio {ratio:.3f}")
        print(f"  per checkpoint (rows flushed, FMU states got and serialised, HDF5 written): "
              f"median {1e3 * np.median(spent):.1f} ms, {1e3 * sum(spent):.0f} ms in all "
              f"= {100 * sum(spent) / t_ckpt:.1f} % of the run")  # fmt: skip
        print(f"  serialised FMU states [bytes]: {state_bytes}")
        print(f"  file size: {(d / 'plain.h5').stat().st_size / 1e6:.2f} MB without, "
              f"{out.stat().st_size / 1e6:.2f} MB with (newest 2 kept)")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
