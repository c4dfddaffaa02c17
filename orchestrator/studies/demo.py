"""A cheap, CPU-bound study for testing the engine and a cluster: forced damped oscillators.

Each case integrates m·x'' + c·x' + k·x = F·cos(ωt) from rest with classical RK4 in pure Python
(so it holds the GIL: only worker processes run cases in parallel) and reports the steady-state
amplitude and the mean power absorbed by the damper, beside the analytic values
X = F / √((k − mω²)² + (cω)²) and P = ½·c·ω²·X². It stands for a one-flap PTO in regular waves.

``hexsim study demo [--cases N] [--periods P] [--workers W] [--out DIR]``
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import Any

from hexsim_common.errors import check_finite, check_positive
from orchestrator.studies.engine import Case


def analytic_response(
    m: float, c: float, k: float, force: float, omega: float
) -> tuple[float, float]:
    """Steady-state amplitude [m] and mean damper power [W] of the forced oscillator."""
    amp = force / math.hypot(k - m * omega**2, c * omega)
    return amp, 0.5 * c * omega**2 * amp**2


def oscillator_case(inputs: dict[str, Any]) -> dict[str, Any]:
    """Integrate one forced oscillator (inputs: mass, damping, stiffness, force, omega, periods)."""
    m = check_positive("mass", inputs["mass"])
    c = check_positive("damping", inputs["damping"])
    k = check_positive("stiffness", inputs["stiffness"])
    f0 = check_finite("force", inputs["force"])
    w = check_positive("omega", inputs["omega"])
    periods = int(check_positive("periods", inputs.get("periods", 40)))
    n_per = int(check_positive("steps_per_period", inputs.get("steps_per_period", 200)))
    dt = 2 * math.pi / w / n_per

    def acc(t: float, x: float, v: float) -> float:
        return (f0 * math.cos(w * t) - c * v - k * x) / m

    x = v = t = 0.0
    n = periods * n_per
    tail = n - max(n_per * periods // 4, n_per)  # measure over the last quarter
    xmax = 0.0
    energy = 0.0
    for i in range(n):
        k1x, k1v = v, acc(t, x, v)
        k2x, k2v = v + 0.5 * dt * k1v, acc(t + 0.5 * dt, x + 0.5 * dt * k1x, v + 0.5 * dt * k1v)
        k3x, k3v = v + 0.5 * dt * k2v, acc(t + 0.5 * dt, x + 0.5 * dt * k2x, v + 0.5 * dt * k2v)
        k4x, k4v = v + dt * k3v, acc(t + dt, x + dt * k3x, v + dt * k3v)
        x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        t += dt
        if i >= tail:
            xmax = max(xmax, abs(x))
            energy += c * v * v * dt
    amp_ref, p_ref = analytic_response(m, c, k, f0, w)
    return {
        "amplitude_m": xmax,
        "mean_power_W": energy / ((n - tail) * dt),
        "amplitude_ref_m": amp_ref,
        "mean_power_ref_W": p_ref,
        "steps": n,
    }


def demo_cases(n: int, periods: int = 40, study: str = "demo") -> list[Case]:
    """``n`` oscillators of a flap-like size with forcing periods spread over 3..12 s."""
    cases = []
    for i in range(n):
        period = 3.0 + 9.0 * i / max(n - 1, 1)
        inputs = {
            "mass": 5.0e7,
            "damping": 1.0e7,
            "stiffness": 1.6e8,
            "force": 1.0e7,
            "omega": 2 * math.pi / period,
            "periods": periods,
            "steps_per_period": 200,
        }
        cases.append(Case(study, inputs, label=f"T={period:.2f}s"))
    return cases


def main(argv: Sequence[str] | None = None) -> int:
    """``hexsim study demo``: run the oscillator sweep and write its table."""
    from orchestrator.studies.options import add_engine_options, run_and_aggregate

    p = argparse.ArgumentParser(prog="hexsim study demo", description=__doc__.split("\n")[0])
    p.add_argument("--cases", type=int, default=16)
    p.add_argument("--periods", type=int, default=40)
    add_engine_options(p, default_out="results/demo")
    args = p.parse_args(argv)
    cases = demo_cases(args.cases, args.periods)
    run_and_aggregate("demo", cases, oscillator_case, args, settings=vars(args))
    return 0
