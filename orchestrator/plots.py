"""Plots of a result: time series with units, an optional PSD, wave elevation beside the responses.

Values are shown in the paper's units (degrees for angles, kW, kN, kN.m, MPa, rpm for the rotor);
results stay SI. With no variable named, :data:`DEFAULT_PANELS` picks platform motions, flap angles
and PTO powers, turbine power, rotor speed and blade pitch, tower stress and mooring tensions (the
panels whose variables the result has). The wave elevation is the first panel whenever recorded.
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hexsim_common.errors import HexsimInputError
from orchestrator.summary import ramp_time

WAVE = "hydro.wave_elevation"
DEG = 180.0 / math.pi
# SI unit -> (unit shown, factor)
DISPLAY_UNITS = {
    "rad": ("deg", DEG),
    "rad/s": ("deg/s", DEG),
    "rad/s2": ("deg/s2", DEG),
    "W": ("kW", 1e-3),
    "N": ("kN", 1e-3),
    "N.m": ("kN.m", 1e-3),
    "Pa": ("MPa", 1e-6),
}
# variables shown in their own unit, whatever DISPLAY_UNITS says
DISPLAY_VARIABLES = {"turbine.rotor_speed": ("rpm", 30.0 / math.pi)}
DEFAULT_PANELS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("platform translation", ("hydro.x", "hydro.y", "hydro.z")),
    ("platform rotation", ("hydro.roll", "hydro.pitch", "hydro.yaw")),
    ("flap angle", ("hydro.flap?_angle",)),
    ("PTO power", ("hydro.flap?_pto_power",)),
    ("turbine power", ("turbine.power_elec",)),
    ("rotor speed", ("turbine.rotor_speed",)),
    ("blade pitch", ("turbine.blade_pitch",)),
    ("tower base stress", ("turbine.tower_base_stress",)),
    ("mooring tension", ("mooring.tension?",)),
)


@dataclass
class Panel:
    """One row of the figure: variables sharing a unit (shown unit, factor from SI)."""

    title: str
    variables: list[str]
    unit: str
    factor: float


def display_unit(name: str, unit: str) -> tuple[str, float]:
    """The unit a variable is plotted in and the factor from its stored unit."""
    if name in DISPLAY_VARIABLES and unit == "rad/s":
        return DISPLAY_VARIABLES[name]
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def match(columns: Sequence[str], pattern: str) -> list[str]:
    """Columns equal to ``pattern`` or matching it as a glob, in the result's order."""
    if pattern in columns:
        return [pattern]
    return [c for c in columns if fnmatch.fnmatchcase(c, pattern)]


def _group(title: str, names: list[str], units: dict[str, str]) -> list[Panel]:
    """Panels of ``names``, one per shown unit (first-seen order)."""
    out: dict[tuple[str, float], Panel] = {}
    for n in names:
        u, f = display_unit(n, units.get(n, ""))
        key = (u, f)
        if key not in out:
            out[key] = Panel(title or n, [], u, f)
        out[key].variables.append(n)
    panels = list(out.values())
    for p in panels:
        if not title and len(p.variables) > 1:
            p.title = p.unit or "-"
    return panels


def panels_for(df, patterns: Sequence[str] = ()) -> list[Panel]:
    """The panels for the named variables/globs, or the default panels; wave elevation first.

    Raises :class:`HexsimInputError` naming a pattern that matches no recorded variable.
    """
    columns = list(df.columns)
    units = df.attrs.get("units", {})
    panels: list[Panel] = []
    if patterns:
        names: list[str] = []
        for p in patterns:
            found = match(columns, p)
            if not found:
                some = ", ".join(columns[:8]) + (", ..." if len(columns) > 8 else "")
                raise HexsimInputError(p, f"no such variable in the result (it has {some})")
            names += [n for n in found if n not in names and n != WAVE]
        panels = _group("", names, units)
    else:
        for title, pats in DEFAULT_PANELS:
            names = [n for p in pats for n in match(columns, p)]
            if names:
                panels += _group(title, names, units)
        if not panels:
            panels = _group("", [c for c in columns if c != WAVE][:6], units)
    if WAVE in columns:
        u, f = display_unit(WAVE, units.get(WAVE, "m"))
        panels.insert(0, Panel("wave elevation", [WAVE], u, f))
    return panels


def psd(t: np.ndarray, x: np.ndarray, min_periods: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """One-sided PSD of ``x`` (Welch, Hann windows of half the record, linear detrend).

    Returns (frequency [Hz], PSD [unit^2/Hz]). Needs a uniform time step.
    """
    from scipy.signal import welch

    if len(t) < 2 * min_periods:
        raise HexsimInputError("time series", f"too short for a PSD ({len(t)} samples)")
    dt = float(np.median(np.diff(t)))
    nper = max(min_periods * 2, len(t) // 2)
    return welch(x, fs=1.0 / dt, nperseg=nper, detrend="linear")


def plot_result(
    df,
    patterns: Sequence[str] = (),
    with_psd: bool = False,
    title: str = "",
    f_max: float = 0.5,
):
    """A matplotlib Figure of the result's panels (and their PSDs after the ramp).

    Each time-series axis has y label ``<title> [<unit>]`` and one line per variable, labelled with
    the variable's name; PSD axes (right column) ``PSD [<unit>^2/Hz]`` against frequency [Hz].
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    panels = panels_for(df, patterns)
    ncol = 2 if with_psd else 1
    fig, axes = plt.subplots(
        len(panels),
        ncol,
        figsize=(11 if with_psd else 8, 1.9 * len(panels) + 0.8),
        squeeze=False,
        sharex="col",
        gridspec_kw={"width_ratios": [2, 1]} if with_psd else None,
    )
    t = df.index.to_numpy()
    after = t >= t[0] + ramp_time(df) if len(t) else np.ones(0, bool)
    if with_psd and after.sum() < 16:
        after = np.ones_like(t, dtype=bool)
    for row, p in enumerate(panels):
        ax = axes[row, 0]
        for n in p.variables:
            ax.plot(t, df[n].to_numpy() * p.factor, lw=0.8, label=n)
        ax.set_ylabel(f"{p.title} [{p.unit}]" if p.unit else p.title)
        ax.grid(alpha=0.3)
        if len(p.variables) > 1:
            ax.legend(fontsize=7, loc="upper right", ncol=len(p.variables))
        if with_psd:
            ax2 = axes[row, 1]
            for n in p.variables:
                f, s = psd(t[after], df[n].to_numpy()[after] * p.factor)
                keep = (f <= f_max) & (s > 0)  # a constant signal has no spectrum to show
                ax2.semilogy(f[keep], s[keep], lw=0.8, label=n)
            top = max((ln.get_ydata().max(initial=0.0) for ln in ax2.get_lines()), default=0.0)
            if top > 0:
                ax2.set_ylim(top * 1e-8, top * 3)  # eight decades below the highest peak
            ax2.set_ylabel(f"PSD [{p.unit}^2/Hz]" if p.unit else "PSD [1/Hz]")
            ax2.grid(alpha=0.3, which="both")
    axes[-1, 0].set_xlabel("time [s]")
    if with_psd:
        axes[-1, 1].set_xlabel("frequency [Hz]")
        axes[0, 1].set_title(f"after the {ramp_time(df):g} s ramp", fontsize=8)
    meta = df.attrs.get("meta", {})
    head = title or meta.get("scenario_name", "") or "hexsim result"
    if meta.get("complete") is False:  # a partial result is plotted, and said to be
        head += f" (INCOMPLETE: {meta.get('stop_reason', '')})"
    fig.suptitle(head, fontsize=10)
    fig.tight_layout()
    return fig


def save_figure(fig, out: str | Path, title: str = "hexsim plot") -> Path:
    """Write ``fig`` as PNG/SVG/PDF (by suffix) or as a self-contained HTML page (inline SVG)."""
    import io

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    suffix = out.suffix.lower()
    if suffix in (".html", ".htm"):
        import matplotlib

        buf = io.StringIO()
        with matplotlib.rc_context({"svg.fonttype": "none"}):  # text stays text
            fig.savefig(buf, format="svg")
        svg = buf.getvalue()
        svg = svg[svg.index("<svg") :]
        from html import escape

        out.write_text(
            '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f"<title>{escape(title)}</title>\n"
            "<style>body{font-family:sans-serif;margin:1em} svg{max-width:100%;height:auto}"
            "</style>\n</head>\n<body>\n"
            f"<h1>{escape(title)}</h1>\n{svg}\n</body>\n</html>\n"
        )
    elif suffix in (".png", ".svg", ".pdf"):
        fig.savefig(out, dpi=120)
    else:
        raise HexsimInputError(str(out), "output must end in .png, .svg, .pdf or .html")
    return out
