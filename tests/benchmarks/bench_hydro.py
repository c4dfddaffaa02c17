"""Benchmark of the hydro FMU: FMI step cost, standalone 600-s irregular run, the model's step
(modal and dense exact step), nonlinear statics.

    OPENBLAS_NUM_THREADS=1 python tests/benchmarks/bench_hydro.py [database.h5] [--before OLD.fmu]

(one BLAS thread: the step's matrices are small, and BLAS threads only contend on a shared
machine — compare with and without.) Without an argument it uses the shipped baseline
database if present, else the small capytaine test system of
tests/hydro/test_dyn_database.py. ``--before OLD.fmu`` (an earlier build's hydro FMU, e.g. from
``hexsim build-fmus`` on the branch point): its slave and this tree's, both from their FMUs'
resources in this process, stepped in turn (same load on both: a shared machine's noise hits
them alike): per step the slave's do_step, the model's step and the slave code around it.
Prints the figures; asserts nothing.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def database_file(tmp: Path) -> tuple[Path, str]:
    if len(sys.argv) > 1:
        return Path(sys.argv[1]), sys.argv[1]
    from hydro_fmu.io.bemio import BASELINE_FILE, write_bemio_h5

    if BASELINE_FILE.is_file():
        return BASELINE_FILE, "baseline"
    from tests.hydro.test_dyn_database import small_system

    db, _, _ = small_system()
    return write_bemio_h5(db, tmp / "small.h5"), "small test system"


def bench_fmi(fmu: Path, n_steps: int = 3000) -> np.ndarray:
    from fmpy import extract, instantiate_fmu, read_model_description

    md = read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    inst = instantiate_fmu(extract(str(fmu)), md)
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.setInteger([refs["wave_kind"]], [2])
    inst.setReal([refs["wave_height"], refs["wave_period"]], [2.85, 10.04])
    inst.setBoolean([refs["wave_period_is_te"]], [True])
    inst.exitInitializationMode()
    ins = [refs[f"{s}_{n}"] for s in ("aero", "moor") for n in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")]
    outs = [
        refs[n]
        for n in (
            "x",
            "y",
            "z",
            "roll",
            "pitch",
            "yaw",
            "vx",
            "vy",
            "vz",
            "wx",
            "wy",
            "wz",
            "ax",
            "ay",
            "az",
            "alphax",
            "alphay",
            "alphaz",
        )
    ]
    vals = [0.0] * 12
    t, dt = 0.0, 0.02
    times = np.empty(n_steps)
    for k in range(n_steps):
        t0 = time.perf_counter()
        inst.setReal(ins, vals)
        inst.doStep(t, dt)
        inst.getReal(outs)
        times[k] = time.perf_counter() - t0
        t += dt
    inst.terminate()
    inst.freeInstance()
    return times


def bench_dyn_step(
    dyn, modal: bool, drag: bool = True, n_steps: int = 3000, repeat: int = 5
) -> float:
    """Best-of-``repeat`` cost of one 0.02-s step (+ reading the FMU outputs) [us], with the
    exact step in modal coordinates or as the dense [Phi | G0 | G1] product, with or without
    the Morison drag."""
    import dataclasses

    from hydro_fmu.timedomain.dynamics import HydroDynamics

    d = HydroDynamics(
        dyn.model, dyn.waves, dyn.pto, dataclasses.replace(dyn.opt, modal=modal),
        radiation_model=dyn.rad, morison=dyn.morison if drag else None,
    )  # fmt: skip
    f = np.zeros(6)
    d.step(0.0, 0.02, f)  # set-up of the step (discretisation, modal basis) not timed
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n_steps):
            d.step(d.t, 0.02, f)
            d.output_values()
        best = min(best, time.perf_counter() - t0)
    return best / n_steps * 1e6


def step_parts(dyn, n: int = 500, repeat: int = 30) -> dict[str, float]:
    """Where one modal step with the Morison drag goes [us, min over ``repeat`` means of ``n``
    calls]: the whole step and the output take an FMU makes, the wave product (excitation and
    drag wave rows in one complex product, with the phasors' rotation), the drag force, and the
    rest (forcing sums, the modal products, outputs)."""
    import timeit

    from hydro_fmu.timedomain.dynamics import HydroDynamics

    d = HydroDynamics(dyn.model, dyn.waves, dyn.pto, dyn.opt, radiation_model=dyn.rad,
                      morison=dyn.morison)  # fmt: skip
    f, index = np.zeros(6), np.array(HydroDynamics.OUTPUT_INDEX)
    for _ in range(3000):  # past the ramp
        d.step(d.t, 0.02, f)

    def step():
        d.step(d.t, 0.02, f)
        d.output_buffer.take(index)

    def best(fn) -> float:
        return min(timeit.repeat(fn, number=n, repeat=repeat)) / n * 1e6

    t, exc, st = d.t, d.exc, d.exc.get_state()

    def wave():
        exc.set_state(st)
        exc.at_next(t, 0.02)

    ph, u, rows = exc.phasor_at(t), d.output_buffer[9:18].copy(), exc.extra_at(t)
    out = {"step + output take": best(step),
           "wave product": best(wave) - best(lambda: exc.set_state(st)),
           "drag force": best(lambda: d.morison.force(t, u, ph, rows))}  # fmt: skip
    out["rest"] = out["step + output take"] - out["wave product"] - out["drag force"]
    return out


def _fmu_slave(fmu: Path, where: Path, package: str):
    """The hydro slave of ``fmu`` from its resources, imported as ``package`` (an earlier
    build's copy renamed, so that two builds live in one process), initialised for the
    benchmark's sea (JONSWAP Hm0 2.85 m, Te 10.04 s)."""
    import importlib
    import zipfile

    zipfile.ZipFile(fmu).extractall(where)
    res = where / "resources"
    old = next(p.name for p in res.iterdir() if p.name.startswith("_hexsim_") and p.is_dir())
    module = (res / "slavemodule.txt").read_text().strip()
    for f in [*res.rglob("*.py")]:
        f.write_text(f.read_text().replace(old, package))
    (res / old).rename(res / package)
    (res / f"{module}.py").rename(res / f"{package}_slave.py")
    sys.path.insert(0, str(res))
    cls = importlib.import_module(f"{package}_slave").HexsimHydro
    slave = cls(instance_name=package, resources=str(res), visible=False, logger=None)
    for k, v in {"wave_kind": 2, "wave_height": 2.85, "wave_period": 10.04,
                 "wave_period_is_te": True}.items():  # fmt: skip
        setattr(slave, k, v)
    slave._fmi_bind(None)
    if not slave.exit_initialization_mode():
        raise RuntimeError(f"{fmu}: {slave.last_error}")
    return slave


def bench_before_after(before: Path, now: Path, tmp: Path, n_steps: int = 5000) -> None:
    """The slaves of two builds stepped in turn (order alternating): medians per step [us]."""
    slaves = {"before": _fmu_slave(before, tmp / "before", "_hexsim_before"),
              "now": _fmu_slave(now, tmp / "now", "_hexsim_now")}  # fmt: skip
    times = {k: ([], []) for k in slaves}  # do_step, model step
    for label, sl in slaves.items():
        inner, model = sl._dyn.step, times[label][1]

        def timed(*a, inner=inner, model=model):
            t0 = time.perf_counter_ns()
            inner(*a)
            model.append(time.perf_counter_ns() - t0)

        sl._dyn.step = timed
    order, t = list(slaves.items()), 0.0
    for k in range(n_steps):
        for label, sl in order if k % 2 else order[::-1]:
            t0 = time.perf_counter_ns()
            if not sl.do_step(t, 0.02):
                raise RuntimeError(sl.last_error)
            times[label][0].append(time.perf_counter_ns() - t0)
        t += 0.02
    print(f"== hydro slave per step, {n_steps} steps of 0.02 s, the two builds in turn "
          f"(medians, us; each timer adds ~0.2 us):")  # fmt: skip
    res = {}
    for label, (step, model) in times.items():
        step, model = np.array(step[500:]) / 1e3, np.array(model[500:]) / 1e3
        res[label] = r = (np.median(step), np.median(model), np.median(step - model))
        print(f"  {label:6s}: do_step {r[0]:6.1f} = model {r[1]:6.1f} + slave code {r[2]:5.1f}")
    b, a = res["before"], res["now"]
    print(f"  now / before: do_step {a[0] / b[0]:.2f}, model {a[1] / b[1]:.2f}, slave code "
          f"{a[2] / b[2]:.2f}")  # fmt: skip


def main() -> None:
    from hydro_fmu.build import build_hydro_fmu
    from hydro_fmu.timedomain.assemble import build_dynamics

    before = None
    if "--before" in sys.argv:
        i = sys.argv.index("--before")
        before = Path(sys.argv[i + 1]).resolve()
        del sys.argv[i : i + 2]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        db, label = database_file(tmp)
        print(f"database: {label} ({db})")
        t0 = time.perf_counter()
        dyn = build_dynamics(
            db, wave_kind=2, wave_height=2.85, wave_period=10.04, wave_period_is_te=True
        )
        print(
            f"model set-up (reduction + radiation fit): {time.perf_counter() - t0:.2f} s, "
            f"{dyn.rad.n_states} radiation states, state size {dyn.nx}"
        )
        t0 = time.perf_counter()
        dyn.run(600.0, 0.02)
        print(
            f"standalone 600-s JONSWAP run (dt 0.02 s, 200 components): "
            f"{time.perf_counter() - t0:.2f} s"
        )
        n_drag = 0 if dyn.morison is None else dyn.morison.strips.n
        for modal in (True, False):
            us0 = bench_dyn_step(dyn, modal, drag=False)
            us1 = bench_dyn_step(dyn, modal, drag=True)
            print(
                f"HydroDynamics.step, {'modal' if modal else 'dense'} exact step: {us0:.1f} us "
                f"without drag, {us1:.1f} us with the Morison drag ({n_drag} strip directions, "
                f"{dyn.waves.omega.size} wave components): x{us1 / us0:.2f}"
            )
        if dyn.morison is not None:
            parts = step_parts(dyn)
            print("modal step with drag, parts (us): "
                  + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()))  # fmt: skip
        fmu = build_hydro_fmu(tmp / "hydro.fmu", database=db)
        if before is not None:
            bench_before_after(before, fmu, tmp)
        times = bench_fmi(fmu)
        print(
            f"FMI step (set 12 inputs, doStep 0.02 s, get 18 outputs), {len(times)} steps: "
            f"median {np.median(times) * 1e6:.1f} us, p90 {np.percentile(times, 90) * 1e6:.1f} "
            f"us"
        )
    # nonlinear hydrostatics: the exact Q(q) of the baseline design, one call per step by
    # default (hydrostatics 1), one per RK4 stage with hydrostatics 2
    from hydro_fmu.design.hydrostatics import HydrostaticModel
    from hydro_fmu.design.platform import load_design

    model = HydrostaticModel(load_design(ROOT / "hydro_fmu" / "data" / "baseline.toml"))
    q = np.r_[0.1, 0.0, -0.05, 0.01, 0.02, 0.0, 0.1, -0.1, 0.05]
    model.generalized_force(q)
    n = 50
    t0 = time.perf_counter()
    for _ in range(n):
        model.generalized_force(q)
    dt_q = (time.perf_counter() - t0) / n
    print(
        f"nonlinear hydrostatics: Q(q) of the baseline design {dt_q * 1e3:.2f} ms per call, "
        f"so ~{dt_q * 30000:.0f} s per 600 s at h = 0.02 s with one call per step "
        f"(hydrostatics 1), ~{5 * dt_q * 30000:.0f} s with every RK4 stage (hydrostatics 2)"
    )


if __name__ == "__main__":
    main()
