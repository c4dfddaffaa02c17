"""Study ``co-design`` in fast mode: PTO damping per flap and controller gains together, every
design in the frequency domain (one hydro database: the variables keep the hull), and the Pareto
front of WEC power (max), turbine power (max), expected max pitch (min) and tower DEL (min).

    hexsim study co-design [--n 200] [--scenario baseline-0deg] [--seed 0] [--workers N]
                           [--out results/co-design]

Variables (uniform random samples, seeded): PTO damping of each flap as a factor 0.25..2.5 of the
FMU's K_p,opt at the sea's period, the pitch loop's omega_pc 0.15..0.5 rad/s and the floating
feedback gain kp_float 0..0.6 s/m (the turbine FMU's parameters). With ``--workers`` > 1 the
designs are evaluated on a Dask local cluster of that many processes.
"""

from __future__ import annotations

import argparse
import copy
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

STUDY = "co-design"
BOUNDS = {
    "pto_factor_1": (0.25, 2.5),
    "pto_factor_2": (0.25, 2.5),
    "pto_factor_3": (0.25, 2.5),
    "omega_pc": (0.15, 0.5),
    "kp_float": (0.0, 0.6),
}
OBJECTIVES = {"wec_power_W": "max", "turbine_power_W": "max", "pitch_max_deg": "min",
              "tower_del_Nm": "min"}  # fmt: skip


def samples(n: int, seed: int = 0) -> list[dict[str, float]]:
    """``n`` random designs within :data:`BOUNDS`."""
    rng = np.random.default_rng(seed)
    return [{k: float(rng.uniform(lo, hi)) for k, (lo, hi) in BOUNDS.items()} for _ in range(n)]


def pareto_mask(values: np.ndarray, senses: Sequence[str]) -> np.ndarray:
    """True for the non-dominated rows of ``values`` (n, k); senses "max" or "min" per column."""
    v = np.asarray(values, dtype=float) * np.array([-1.0 if s == "max" else 1.0 for s in senses])
    n = len(v)
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        if not keep[i]:
            continue
        dominated = np.all(v <= v[i], axis=1) & np.any(v < v[i], axis=1)
        if dominated.any():
            keep[i] = False
    return keep


def evaluate_design(scenario, design: dict[str, float]) -> dict[str, float]:
    """One design in fast mode: the summary's objectives."""
    from fastmode.api import database_for, evaluate
    from fastmode.inputs import from_scenario
    from hydro_fmu.timedomain.pto_tuning import optimal_pto_damping

    scen = copy.deepcopy(scenario)
    inp = from_scenario(scen)
    kopt = optimal_pto_damping(database_for(), inp.wave_period)
    scen.pto = {"damping": [float(design[f"pto_factor_{i}"] * kopt[i - 1]) for i in (1, 2, 3)]}
    scen.controller = {**(scen.controller or {}), "omega_pc": design["omega_pc"],
                       "kp_float": design["kp_float"]}  # fmt: skip
    s = evaluate(scen).summary
    return {k: float(s[k]) for k in OBJECTIVES}


def evaluate_designs(scenario, designs: list[dict[str, float]]) -> list[dict[str, float]]:
    """:func:`evaluate_design` for a batch (one Dask task: the per-design caches stay warm)."""
    return [evaluate_design(scenario, d) for d in designs]


def batches(designs: list, workers: int, per_worker: int = 8) -> list[list]:
    """``designs`` in about ``per_worker`` batches per worker, in order."""
    n = max(1, -(-len(designs) // (workers * per_worker)))
    return [designs[i : i + n] for i in range(0, len(designs), n)]


def _plot(table, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    front = table["pareto"].to_numpy()
    pairs = (("tower_del_Nm", "wec_power_W"), ("pitch_max_deg", "wec_power_W"),
             ("turbine_power_W", "wec_power_W"))  # fmt: skip
    for ax, (x, y) in zip(axes, pairs, strict=True):
        ax.scatter(table[x], table[y], s=6, c="0.7", label="designs")
        ax.scatter(table[x][front], table[y][front], s=12, c="C3", label="Pareto (4 objectives)")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
    axes[0].legend()
    fig.tight_layout()
    p = out / "pareto.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """``hexsim study co-design``."""
    import pandas as pd

    from orchestrator.scenarios import load_scenario

    p = argparse.ArgumentParser(prog=f"hexsim study {STUDY}", description=__doc__.split("\n")[0])
    p.add_argument("--n", type=int, default=200, help="number of designs (default 200)")
    p.add_argument("--scenario", default="baseline-0deg", help="scenario (default baseline-0deg)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1, help="Dask worker processes (default 1)")
    p.add_argument("--out", default=f"results/{STUDY}")
    args = p.parse_args(argv)
    if args.n < 1:
        from hexsim_common.errors import HexsimInputError

        raise HexsimInputError("--n", f"must be >= 1, got {args.n}")
    scen = load_scenario(args.scenario)
    designs = samples(args.n, args.seed)
    t0 = time.perf_counter()
    if args.workers > 1:
        import dask
        from dask.distributed import Client, LocalCluster

        # Dask's nanny sets MALLOC_TRIM_THRESHOLD_=65536 in its workers, which turns glibc's
        # dynamic mmap threshold off: every numpy temporary above 128 kB is then mmapped afresh
        # (page faults; measured: 0.5 CPU-s per design, 46 % of it in the kernel, against 0.19 s
        # in one process). Unset here: a design's arrays are small and short-lived.
        trim = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}
        with dask.config.set(trim), LocalCluster(n_workers=args.workers, threads_per_worker=1,
                                                 processes=True) as lc:  # fmt: skip
            with Client(lc) as client:
                remote = client.scatter(scen, broadcast=True)  # sent once, not per task
                parts = batches(designs, args.workers)
                futures = client.map(evaluate_designs, [remote] * len(parts), parts, pure=False)
                results = [r for part in client.gather(futures) for r in part]
    else:
        results = [evaluate_design(scen, d) for d in designs]
    wall = time.perf_counter() - t0
    table = pd.DataFrame([{**d, **r} for d, r in zip(designs, results, strict=True)])
    table["pareto"] = pareto_mask(table[list(OBJECTIVES)].to_numpy(), list(OBJECTIVES.values()))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "co-design.csv", index=False)
    plot = _plot(table, out)
    n_front = int(table["pareto"].sum())
    print(f"co-design: {args.n} designs in {wall:.1f} s ({wall / args.n * 1e3:.0f} ms each, "
          f"{args.workers} worker(s)); {n_front} on the Pareto front")  # fmt: skip
    print(f"wrote {out / 'co-design.csv'}, {plot}")
    return 0
