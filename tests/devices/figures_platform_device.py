"""Figures of docs/devices.md "Our platform as a device FMU" that no unit test asserts (run from
the repository root, niced; one run each):

``python -m tests.devices.figures_platform_device hydrostatics THETA_DEG T [HS H_DEV H_TODAY]``
    today's hydrostatics = HS (1, 2: exact prisms, Euler-angle rates, RK4) against the device's
    nonlinear hydrostatics (statics_update step, stage) on the prisms ``hexsim device platform``
    writes, and the device's linear hydrostatics (how much they move the motion): still water,
    flap 1 locked at THETA, flaps 2, 3 at 0, the rest load -Q0 held, T seconds.
``python -m tests.devices.figures_platform_device flap-pitch THETA_DEG DURATION WINDOW``
    the flap-pitch study's default case (hydrostatics 1) through ``run_case`` with today's system
    and with the platform device FMU whose file names the prisms (built here) in hydro's place.
``python -m tests.devices.figures_platform_device studies``
    one short case of each coupled study with today's system and with the platform device FMU
    in hydro's place (``HEXSIM_HYDRO_FMU``): which run, their summaries' largest difference.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

WORK = Path(tempfile.gettempdir()) / "hexsim_platform_device_figures"


def prism_device_toml(out: Path) -> Path:
    """The platform's device file as ``hexsim device platform`` writes it (today's ``[fmu]``,
    its design's prisms as hull meshes beside it)."""
    from hydro_fmu.device.platform import write_platform_device
    from hydro_fmu.io.bemio import BASELINE_FILE, load_baseline

    return write_platform_device(load_baseline(), BASELINE_FILE.as_posix(),
                                 out / "platform_prisms.toml")  # fmt: skip


def hydrostatics(theta_deg: float, duration: float, hs: int = 1, h_dev: float = 0.02,
                 h_today: float = 0.02) -> None:  # fmt: skip
    from hydro_fmu.device.dynamics import DeviceDynamics
    from hydro_fmu.device.file import load_device
    from hydro_fmu.device.model import build_device_model
    from hydro_fmu.io.bemio import BASELINE_FILE
    from hydro_fmu.timedomain.assemble import build_dynamics

    theta = math.radians(theta_deg)
    WORK.mkdir(exist_ok=True)
    dev = load_device(prism_device_toml(WORK))
    for j in dev.joints:
        if j.pto is not None:
            j.pto.damping, j.pto.end_stops = 0.0, None
    ddyn = DeviceDynamics(build_device_model(dev), None, h_dev, hydrostatics="nonlinear",
                          locked=[6, 7, 8], statics_update="stage" if hs == 2 else "step")
    lin = DeviceDynamics(build_device_model(dev), None, h_dev, locked=[6, 7, 8])
    lin.X[6] = theta
    ddyn.X[6] = theta
    tdyn = build_dynamics(BASELINE_FILE, internal_step=h_today, hydrostatics=hs, pto_mode=1,
                          pto_angle=(theta, 0, 0), wave_kind=0)  # fmt: skip
    tdyn.reset()
    f = -tdyn.model.static_force[:6]  # the mooring's pull at rest, held
    dt, n = 0.1, int(round(duration / 0.1))
    a, b, c = np.zeros((n + 1, 9)), np.zeros((n + 1, 9)), np.zeros((n + 1, 9))
    a[0], b[0], c[0] = tdyn.X[:9], ddyn.X[:9], lin.X[:9]
    for k in range(n):
        tdyn.step(k * dt, dt, f)
        ddyn.step(k * dt, dt, {"reference_point": f})
        lin.step(k * dt, dt, {"reference_point": f})
        a[k + 1], b[k + 1], c[k + 1] = tdyn.X[:9], ddyn.X[:9], lin.X[:9]
    for i, name in ((0, "x"), (2, "z"), (4, "pitch")):
        span, diff = np.ptp(a[:, i]), np.abs(a[:, i] - b[:, i]).max()
        moved = np.abs(a[:, i] - c[:, i]).max()
        print(f"{name}: range {span:.4g}, final today {a[-1, i]:.8g} device {b[-1, i]:.8g}, "
              f"max difference {diff:.3g} = {diff / span:.3g} of the range; linear "
              f"hydrostatics differ by {moved / span:.3g}")  # fmt: skip


def _systems(device_fmu: Path) -> dict[str, str]:
    from orchestrator.studies import cases

    os.environ.pop(cases.HYDRO_FMU_ENV, None)
    out = {"today": cases.prepare_system()[0]}
    os.environ[cases.HYDRO_FMU_ENV] = str(device_fmu)
    out["device"] = cases.prepare_system()[0]
    os.environ.pop(cases.HYDRO_FMU_ENV)
    return out


def _build(toml: Path) -> Path:
    from orchestrator.cli import main

    fmu = toml.with_suffix(".fmu")
    if main(["device", "build", str(toml), "--out", str(fmu)]) != 0:
        raise RuntimeError(f"cannot build {toml}")
    return fmu


def _relative(a: dict, b: dict) -> dict[str, float]:
    """|a - b| / |a| of the float summary figures of two cases (timings left out)."""
    skip = ("wall_time_s", "realtime_factor")
    return {k: abs(a[k] - b[k]) / max(abs(a[k]), 1e-30) for k in a
            if isinstance(a[k], float) and isinstance(b.get(k), float)
            and math.isfinite(a[k]) and k not in skip}  # fmt: skip


def _compare(todo: dict, systems: dict[str, str]) -> dict[str, dict]:
    """Run each case with each system; print the largest relative differences of the
    summaries (device against today's); returns today's summaries."""
    from orchestrator.studies.cases import run_case

    todays = {}
    for name, inputs in todo.items():
        out = {}
        for s, path in systems.items():
            t0 = time.time()
            try:
                out[s], msg = run_case(inputs, system=path), "ran"
            except Exception as exc:  # noqa: BLE001 - a refusal is the figure
                out[s], msg = None, f"refused: {str(exc)[:400]}"
            print(f"{name} [{s}] {msg} ({time.time() - t0:.0f} s)", flush=True)
        todays[name] = out["today"]
        if out["today"] and out["device"]:
            a, b = out["today"], out["device"]
            rel = _relative(a, b)
            worst = sorted(rel.items(), key=lambda x: -x[1])[:3]
            print(f"   {len(rel)} summary figures, largest relative differences {worst}")
            for k in a:
                if k.startswith("mean:"):
                    print(f"   {k}: today {a[k]:.9g}, device {b[k]:.9g}, {b[k] - a[k]:.3g}")
    return todays


def flap_pitch(theta_deg: float, duration: float, window: float) -> None:
    from orchestrator.studies.flap_pitch import time_domain_cases

    WORK.mkdir(exist_ok=True)
    inputs = time_domain_cases([theta_deg], duration, window)[0].inputs
    inputs["means"] = ["hydro.pitch", "hydro.z", "hydro.x"]
    _compare({f"flap-pitch {theta_deg:g} deg": inputs},
             _systems(_build(prism_device_toml(WORK))))  # fmt: skip


def studies(duration: float = 20.0) -> None:
    import dataclasses

    import pandas as pd

    from hydro_fmu.io.bemio import load_baseline, write_bemio_h5
    from orchestrator.cli import main
    from orchestrator.studies.cases import builtin_scenario, with_changes
    from orchestrator.studies.flap_pitch import time_domain_cases
    from orchestrator.studies.headings import headings_cases
    from orchestrator.studies.power_curve import coupled_cases
    from orchestrator.studies.wave_aep import wave_aep_cases

    WORK.mkdir(exist_ok=True)
    db = load_baseline()
    m = db.mass_matrices.copy()
    m[1:4] *= 1.1
    heavy = write_bemio_h5(dataclasses.replace(db, mass_matrices=m), WORK / "heavy_flaps.h5")
    toml = WORK / "platform.toml"
    if main(["device", "platform", "--out", str(toml)]) != 0:
        raise RuntimeError("hexsim device platform failed")
    states = pd.DataFrame([{"hm0_m": 2.0, "te_s": 8.0, "weight": 1.0, "label": "s1"}])
    base = with_changes(builtin_scenario("baseline-0deg"),
                        {"duration": duration, "output.interval": 0.1})  # fmt: skip
    todo = {
        "headings 30 deg": headings_cases(duration, 30.0)[1].inputs,
        "wave-aep": wave_aep_cases(states, duration, 5.0)[0].inputs,
        "power-curve 11 m/s": coupled_cases([11.0], duration, 10.0)[0].inputs,
        "flap-pitch default (hydrostatics 1)": time_domain_cases([30.0], duration, 10.0)[0].inputs,
        "flap-pitch paper preset": time_domain_cases([30.0], duration, 10.0, preset="paper")[0]
        .inputs,
        "sensitivity's hydro.database_file (heavy flaps)": {
            "scenario": with_changes(base, {"parameters.hydro.database_file": str(heavy)})
        },
    }
    systems = _systems(_build(toml))
    todays = _compare(todo, systems)
    # how much today's hydrostatics = 1 moves the flap-pitch default's summary (vs 0)
    from orchestrator.studies.cases import run_case

    name = "flap-pitch default (hydrostatics 1)"
    inputs = dict(todo[name])
    inputs["scenario"] = with_changes(inputs["scenario"], {"parameters.hydro.hydrostatics": 0})
    rel = _relative(todays[name], run_case(inputs, system=systems["today"]))
    print(f"{name}: today's with hydrostatics 0 differs by "
          f"{sorted(rel.items(), key=lambda x: -x[1])[:3]} (relative)")  # fmt: skip


if __name__ == "__main__":
    what, args = sys.argv[1], [float(a) for a in sys.argv[2:]]
    if what == "hydrostatics":
        hydrostatics(args[0], args[1], *([int(args[2])] if len(args) > 2 else []), *args[3:])
    else:
        {"flap-pitch": flap_pitch, "studies": studies}[what](*args)
