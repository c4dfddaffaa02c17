"""Study ``power-curve``: steady operation 3-25 m/s, the paper's two-panel figure, and AEP.

``hexsim study power-curve [--out results/power-curve] [--speeds 3:25:1] [--duration 150]
[--weibull-k 2 --mean-wind 8.5 | --weibull-scale C] [--wind-series FILE]``

Each wind speed runs the turbine model (the FMU's own code, built-in controller) in steady wind for
``--duration`` seconds and averages the last 20 s. Writes ``power_curve.csv``, ``power_curve.png``
(a: blade pitch and generator torque; b: electrical power and rotor speed, with the OpenFAST NREL
5 MW figures as markers) and ``study.json``. AEP = 8760 h x the mean power over a Weibull
distribution (shape k, scale C or mean wind) or over a measured series of hub-height wind speeds
(one value per line, or a CSV column named ``wind``); zero outside cut-in..cut-out.
"""

from __future__ import annotations

import argparse
import json
import math
import tomllib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

HOURS = 8760.0
CUT_IN, CUT_OUT = 3.0, 25.0


def power_at(speeds: np.ndarray, curve_v: np.ndarray, curve_p: np.ndarray) -> np.ndarray:
    """Power from the curve by linear interpolation, zero outside cut-in..cut-out."""
    v = np.asarray(speeds, dtype=float)
    p = np.interp(v, curve_v, curve_p)
    return np.where((v >= CUT_IN) & (v <= CUT_OUT), p, 0.0)


def weibull_aep(curve_v, curve_p, k: float, scale: float, n: int = 20001) -> float:
    """AEP [Wh] = 8760 h x integral of P(v) Weibull(k, scale)(v) dv (trapezoidal, 0-40 m/s)."""
    v = np.linspace(0.0, 40.0, n)
    pdf = (k / scale) * (v / scale) ** (k - 1) * np.exp(-((v / scale) ** k))
    return HOURS * float(np.trapezoid(power_at(v, curve_v, curve_p) * pdf, v))


def series_aep(curve_v, curve_p, series: np.ndarray) -> float:
    """AEP [Wh] = 8760 h x the mean power over a measured wind-speed series."""
    return HOURS * float(np.mean(power_at(series, curve_v, curve_p)))


def weibull_scale_from_mean(mean: float, k: float) -> float:
    return mean / math.gamma(1 + 1 / k)


def _read_series(path: Path) -> np.ndarray:
    from hexsim_common.errors import HexsimInputError

    if not path.is_file():
        raise HexsimInputError("--wind-series", f"file not found: {path}")
    lines = [ln.strip() for ln in path.read_text().splitlines() if ln.strip()]
    col = 0
    if lines and not _is_number(lines[0].split(",")[0]):
        head = [h.strip().lower() for h in lines[0].split(",")]
        if "wind" not in head:
            raise HexsimInputError("--wind-series", "CSV needs a column named 'wind'")
        col, lines = head.index("wind"), lines[1:]
    try:
        v = np.array([float(ln.split(",")[col]) for ln in lines])
    except (ValueError, IndexError):
        raise HexsimInputError("--wind-series", "not a list of wind speeds") from None
    if v.size == 0 or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise HexsimInputError("--wind-series", "needs finite, non-negative wind speeds")
    return v


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _speeds(text: str) -> np.ndarray:
    if ":" in text:
        a, b, c = (float(x) for x in text.split(":"))
        return np.arange(a, b + 1e-9, c)
    return np.array([float(x) for x in text.split(",")])


def _rated_wind(tables, rows: list[dict], duration: float) -> float | None:
    """Lowest wind with 99.5 % of rated power: bisection between the bracketing table rows."""
    from turbine_fmu.steady import steady_point

    target = 0.995 * 5000.0
    hi = next((i for i, r in enumerate(rows) if r["power_kW"] >= target), None)
    if hi is None or hi == 0:
        return rows[hi]["wind_ms"] if hi == 0 else None
    lo_v, hi_v = rows[hi - 1]["wind_ms"], rows[hi]["wind_ms"]
    while hi_v - lo_v > 0.02:
        mid = 0.5 * (lo_v + hi_v)
        if steady_point(tables, mid, duration=duration).power_elec / 1e3 >= target:
            hi_v = mid
        else:
            lo_v = mid
    return round(hi_v, 2)


def figure(rows: list[dict], path: Path, reference: list[list[float]]) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = np.array([r["wind_ms"] for r in rows])
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    a.plot(v, [r["pitch_deg"] for r in rows], "C0-o", ms=3, label="blade pitch")
    a.set_ylabel("blade pitch [deg]", color="C0")
    a2 = a.twinx()
    a2.plot(v, [r["gen_torque_kNm"] for r in rows], "C1-s", ms=3, label="generator torque")
    a2.set_ylabel("generator torque [kN m]", color="C1")
    ref = np.array(reference)
    a.plot(ref[:, 0], ref[:, 2], "kx", label="OpenFAST pitch")
    a.set_title("(a) blade pitch and generator torque")
    a.legend(loc="upper left", fontsize=8)
    b.plot(v, [r["power_kW"] / 1e3 for r in rows], "C2-o", ms=3, label="electrical power")
    b.plot(ref[:, 0], ref[:, 3] / 1e3, "kx", label="OpenFAST power")
    b.set_ylabel("power [MW]", color="C2")
    b2 = b.twinx()
    b2.plot(v, [r["rotor_rpm"] for r in rows], "C3-s", ms=3, label="rotor speed")
    b2.plot(ref[:, 0], ref[:, 1], "k+", label="OpenFAST rotor speed")
    b2.set_ylabel("rotor speed [rpm]", color="C3")
    b.set_xlabel("hub-height wind speed [m/s]")
    b.set_title("(b) power and rotor speed")
    b.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="hexsim study power-curve", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--out", default="results/power-curve", help="output folder")
    p.add_argument("--speeds", default="3:25:1", help="'start:stop:step' or a comma list [m/s]")
    p.add_argument("--duration", type=float, default=150.0, help="seconds per steady case")
    p.add_argument("--weibull-k", type=float, default=2.0, help="Weibull shape k")
    p.add_argument("--mean-wind", type=float, default=8.5, help="Weibull mean hub wind [m/s]")
    p.add_argument("--weibull-scale", type=float, default=None, help="Weibull scale C [m/s]")
    p.add_argument("--wind-series", default=None, help="measured hub wind speeds (file)")
    a = p.parse_args(list(argv) if argv is not None else None)

    from hexsim_common.errors import HexsimInputError
    from turbine_fmu.steady import rpm, steady_point
    from turbine_fmu.tables import DATA, RotorTables

    try:
        speeds = _speeds(a.speeds)
        if speeds.size == 0 or np.any(speeds <= 0):
            raise HexsimInputError("--speeds", "need positive wind speeds")
        if a.weibull_k <= 0 or a.mean_wind <= 0:
            raise HexsimInputError("--weibull-k/--mean-wind", "must be > 0")
        series = _read_series(Path(a.wind_series)) if a.wind_series else None
    except (HexsimInputError, ValueError) as exc:
        print(f"hexsim study power-curve: {exc}")
        return 2
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    tables = RotorTables.from_file()
    rows = []
    for v in speeds:
        s = steady_point(tables, float(v), duration=a.duration)
        rows.append(
            {
                "wind_ms": float(v),
                "rotor_rpm": rpm(s.rotor_speed),
                "pitch_deg": math.degrees(s.pitch),
                "gen_torque_kNm": s.gen_torque / 1e3,
                "power_kW": s.power_elec / 1e3,
                "thrust_kN": s.thrust / 1e3,
                "cp": s.cp,
                "ct": s.ct,
            }
        )
    keys = list(rows[0])
    csv = out / "power_curve.csv"
    csv.write_text(
        ",".join(keys)
        + "\n"
        + "\n".join(",".join(f"{r[k]:.6g}" for k in keys) for r in rows)
        + "\n"
    )
    ref = tomllib.loads((DATA / "nrel5mw_reference.toml").read_text())["steady"]
    png = figure(rows, out / "power_curve.png", ref)
    cv = np.array([r["wind_ms"] for r in rows])
    cp_w = np.array([r["power_kW"] * 1e3 for r in rows])
    scale = a.weibull_scale or weibull_scale_from_mean(a.mean_wind, a.weibull_k)
    aep = weibull_aep(cv, cp_w, a.weibull_k, scale)
    rated = _rated_wind(tables, rows, a.duration)
    summary = {
        "study": "power-curve",
        "settings": {
            "speeds": a.speeds,
            "duration_s": a.duration,
            "weibull_k": a.weibull_k,
            "weibull_scale_ms": scale,
            "wind_series": a.wind_series,
        },
        "figures": [png.name],
        "tables": [csv.name],
        "rated_wind_ms": rated,
        "aep_weibull_GWh": aep / 1e9,
        "mean_power_weibull_MW": aep / HOURS / 1e6,
        "capacity_factor_weibull": aep / HOURS / 5e6,
    }
    if series is not None:
        aep_s = series_aep(cv, cp_w, series)
        summary.update(aep_series_GWh=aep_s / 1e9, mean_power_series_MW=aep_s / HOURS / 1e6)
    (out / "study.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"power curve: {csv} and {png}")
    print(f"rated power (99.5 %) first reached at {rated} m/s")
    print(
        f"AEP (Weibull k={a.weibull_k:g}, C={scale:.3g} m/s): {aep / 1e9:.3f} GWh, "
        f"mean {aep / HOURS / 1e6:.3f} MW"
    )
    if series is not None:
        print(f"AEP (series of {series.size} values): {summary['aep_series_GWh']:.3f} GWh")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
