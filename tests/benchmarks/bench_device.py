"""Benchmark of device models: cost per communication step (0.1 s) of the device time-domain
model (RM3, OSWEC, our platform through its generated device file: Morison drag members and end
stops as today's) against today's platform model (hydro_fmu.timedomain.dynamics, its defaults:
Morison drag, end stops), and of the device FMUs' fmi2DoStep in FMPy.

    OPENBLAS_NUM_THREADS=1 python tests/benchmarks/bench_device.py

All models, then all FMUs, are timed in alternating blocks of 50 steps (the ratios hold on a
busy shared machine). Prints the figures (ratios within one run); asserts nothing.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

DT, N = 0.1, 2000


def bench_models() -> dict[str, float]:
    """Seconds per 0.1-s step of the device models and today's, timed in alternating blocks."""
    from hydro_fmu.device.dynamics import DeviceDynamics
    from hydro_fmu.device.model import build_device_model
    from hydro_fmu.device.platform import platform_device
    from hydro_fmu.io.bemio import BASELINE_FILE, load_baseline
    from hydro_fmu.timedomain.assemble import build_dynamics
    from hydro_fmu.timedomain.waves import regular_waves

    def model(step):
        return (lambda k: step(k * DT)), (lambda: None)

    out = {}
    for name in ("rm3", "oswec"):
        m = build_device_model(name)
        d = DeviceDynamics(m, regular_waves(2.5, 8.0, 0.0, 100.0), internal_step=DT)
        out[
            f"{name} device model (n_q {m.n_q}, {d.rad.n_states} radiation states"
            f"{', K(t) convolution' if d.rad.has_convolution else ''})"
        ] = model(lambda t, d=d: d.step(t, DT))
    db = load_baseline()
    damping = [2e7, 2e7, 2e7]
    for h in (0.1, 0.02):
        today = build_dynamics(
            db,
            wave_kind=1,
            wave_height=2.0,
            wave_period=10.0,
            pto_damping=damping,
            internal_step=h,
        )  # Morison drag and end stops on (today's defaults), as the device file's
        f = -today.model.static_force[:6]
        m = build_device_model(platform_device(db, BASELINE_FILE, damping, end_stops=True), db)
        dev = DeviceDynamics(
            m, regular_waves(2.0, 10.0, 0.0, 20.0), internal_step=h, radiation=today.rad
        )
        out[f"platform today (9 DOF, {today.rad.n_states} states), internal step {h}"] = model(
            lambda t, d=today, f=f: d.step(t, DT, f)
        )
        out[f"platform as a device ({dev.drag.strips.n} drag strips), internal step {h}"] = (
            model(lambda t, d=dev, f=f: d.step(t, DT, {"reference_point": f}))
        )
    return interleaved(out, n=500)


def fmu_stepper(
    fmu: Path,
    inputs: list[str] = (),
    internal_step: float | None = None,
    outputs: list[str] | None = None,
):
    """(step(k): setReal(inputs) + doStep + getReal(outputs; default all) in FMPy, close())."""
    from fmpy import extract, instantiate_fmu, read_model_description

    md = read_model_description(str(fmu))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    if outputs is not None:
        outs = [refs[v] for v in outputs]
    inst = instantiate_fmu(extract(str(fmu)), md)
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.setInteger([refs["wave_kind"]], [1])
    inst.setReal([refs["wave_height"], refs["wave_period"]], [2.5, 8.0])
    if internal_step is not None:
        inst.setReal([refs["internal_step"]], [internal_step])
    inst.exitInitializationMode()
    ins = [refs[v] for v in inputs]
    zeros = [0.0] * len(ins)

    def step(k: int) -> None:
        if ins:
            inst.setReal(ins, zeros)
        inst.doStep(k * DT, DT)
        inst.getReal(outs)

    def close() -> None:
        inst.terminate()
        inst.freeInstance()

    return step, close


def interleaved(steppers: dict, n: int = N, block: int = 50) -> dict[str, float]:
    """Seconds per step of each (step(k), close()) of ``steppers``, timed in alternating
    blocks of ``block`` steps (a shared machine's changing load weighs on all alike)."""
    cost = dict.fromkeys(steppers, 0.0)
    for step, _ in steppers.values():
        step(0)  # the first step makes the step's matrices: not timed
    for b in range(n // block):
        for name, (step, _) in steppers.items():
            t0 = time.perf_counter()
            for k in range(1 + b * block, 1 + (b + 1) * block):
                step(k)
            cost[name] += time.perf_counter() - t0
    for _, close in steppers.values():
        close()
    return {k: v / (n // block * block) for k, v in cost.items()}


def main() -> None:
    from hydro_fmu.device.build import build_device_fmu

    models = bench_models()
    ref = next(v for k, v in models.items() if k.startswith("platform today") and "0.1" in k)
    print("per 0.1-s communication step (ratio to today's platform model at internal step 0.1):")
    for k, v in models.items():
        print(f"  {k:70s} {v * 1e6:9.1f} us  {v / ref:6.2f}x")
    from hydro_fmu.build import build_hydro_fmu
    from hydro_fmu.device.platform import platform_device_toml
    from hydro_fmu.io.bemio import BASELINE_FILE, load_baseline

    six = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        loads = [f"{s}_{n}" for s in ("aero", "moor") for n in six]
        hydro = build_hydro_fmu(tmp / "hydro.fmu")
        from fmpy import read_model_description

        todays = [v.name for v in read_model_description(str(hydro)).modelVariables
                  if v.causality == "output"]  # fmt: skip
        db = load_baseline()  # the device file with today's interface (hexsim device platform)
        text = platform_device_toml(db, BASELINE_FILE, fmu_interface=True)
        (tmp / "platform.toml").write_text(text)
        cases = [
            ("rm3", "rm3", 0.1, [], None),
            ("oswec", "oswec", 0.1, [], None),
            ("platform as a device", tmp / "platform.toml", None, loads, todays),
        ]
        steppers = {"hydro.fmu": fmu_stepper(hydro, inputs=loads)}
        for label, device, h, inputs, outputs in cases:
            fmu = build_device_fmu(device, tmp / f"{label.split()[0]}.fmu")
            steppers[label] = fmu_stepper(fmu, inputs=inputs, internal_step=h, outputs=outputs)
        cost = interleaved(steppers)
        today = cost.pop("hydro.fmu")
        print(
            "FMU setReal(inputs) + doStep + getReal(outputs) in FMPy, timed in alternating "
            "blocks, ratio to hydro.fmu (today's platform FMU, internal step 0.02 s, Morison "
            f"drag on, all outputs): {today * 1e6:.1f} us"
        )
        for label, _, h, _, outputs in cases:
            c = cost[label]
            what = "today's inputs and outputs" if outputs else "all outputs"
            print(f"  {label:22s} (internal step {h or 0.02} s, {what}) {c * 1e6:9.1f} us  "
                  f"{c / today:6.2f}x")  # fmt: skip


if __name__ == "__main__":
    main()
