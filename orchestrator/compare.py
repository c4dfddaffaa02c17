"""Comparison of runs: a table of summary and channel differences, and overlaid time series.

Every run is compared with the first. Rows are the one-screen summary's figures
(:func:`orchestrator.summary.summarize_frame`) and, for every channel all runs have, its mean, std
and max |x| after the longest wave ramp of the runs (one window for all, times within 1 us
alike), and the largest |b(t) - a(t)| over the common time span (b interpolated on a's times).
A row is flagged when a difference exceeds ``rtol`` times its scale: the larger |value| for a
summary figure, the first run's range of the channel for a channel row.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hexsim_common.errors import HexsimInputError
from orchestrator.summary import TIME_TOL, ramp_time, summarize_frame

SUMMARY_KEYS = (
    ("flap 1 power [W]", lambda s: s["flap_power_W"][0]),
    ("flap 2 power [W]", lambda s: s["flap_power_W"][1]),
    ("flap 3 power [W]", lambda s: s["flap_power_W"][2]),
    ("WEC power [W]", lambda s: s["wec_power_W"]),
    ("turbine power [W]", lambda s: s["turbine_power_W"]),
    ("pitch max [deg]", lambda s: s["pitch_max_deg"]),
    ("roll max [deg]", lambda s: s["roll_max_deg"]),
    ("tower stress mean [Pa]", lambda s: s["tower_stress_mean_Pa"]),
    ("tower stress max [Pa]", lambda s: s["tower_stress_max_Pa"]),
)


@dataclass
class Row:
    """One compared figure: its value per run, differences from the first run, flagged or not."""

    label: str
    values: list[float | None]
    diffs: list[float | None] = field(default_factory=list)
    changed: bool = False


def _after_ramp(df, ramp: float):
    t = df.index.to_numpy()
    return df[t >= t[0] + ramp - TIME_TOL] if len(t) and t[-1] > t[0] + ramp else df


def _flag(values: list[float | None], scale: float, rtol: float) -> tuple[list, bool]:
    """Differences from the first value; changed if one exceeds rtol * scale or one is missing."""
    a, diffs, changed = values[0], [], False
    for v in values[1:]:
        if a is None or v is None:
            diffs.append(None)
            changed |= (a is None) != (v is None)
        else:
            diffs.append(v - a)
            changed |= abs(v - a) > rtol * scale
    return diffs, changed


def compare_frames(dfs: Sequence, rtol: float = 1e-3) -> list[Row]:
    """The rows of the comparison of ``dfs`` (at least two runs) with the first."""
    if len(dfs) < 2:
        raise HexsimInputError("runs", "compare needs at least two runs")
    rows: list[Row] = []
    ramp = max(ramp_time(df) for df in dfs)  # one window for all (an import has no ramp)
    summaries = [summarize_frame(df, ramp) for df in dfs]
    for label, get in SUMMARY_KEYS:
        values = [get(s) for s in summaries]
        if all(v is None for v in values):
            continue
        scale = max(abs(v) for v in values if v is not None) or 1.0
        diffs, changed = _flag(values, scale, rtol)
        rows.append(Row(label, values, diffs, changed))
    a = dfs[0]
    units = a.attrs.get("units", {})
    common = [c for c in a.columns if all(c in df.columns for df in dfs[1:])]
    afters = [_after_ramp(df, ramp) for df in dfs]
    ta = a.index.to_numpy()
    for c in common:
        xa = a[c].to_numpy(dtype=float)
        scale = float(np.ptp(xa)) or max(float(np.abs(xa).max()), 1e-12)
        unit = f" [{units[c]}]" if units.get(c) else ""
        for stat, fn in (
            ("mean", np.mean),
            ("std", np.std),
            ("max |x|", lambda x: np.abs(x).max()),
        ):
            values = [float(fn(df[c].to_numpy(dtype=float))) if len(df) else None for df in afters]
            diffs, changed = _flag(values, scale, rtol)
            rows.append(Row(f"{c} {stat}{unit}", values, diffs, changed))
        worst: list[float | None] = [0.0]
        for df in dfs[1:]:
            tb = df.index.to_numpy()
            span = (ta >= max(ta[0], tb[0])) & (ta <= min(ta[-1], tb[-1]))
            if not span.any():
                worst.append(None)
                continue
            xb = np.interp(ta[span], tb, df[c].to_numpy(dtype=float))
            worst.append(float(np.abs(xb - xa[span]).max()))
        changed = any(w is None or w > rtol * scale for w in worst[1:])
        rows.append(Row(f"{c} max |b(t)-a(t)|{unit}", worst, worst[1:], changed))
    return rows


def channels_not_in_all(dfs: Sequence) -> list[str]:
    """Channels some runs have and others do not (first-seen order)."""
    seen: list[str] = []
    for df in dfs:
        seen += [c for c in df.columns if c not in seen]
    return [c for c in seen if not all(c in df.columns for df in dfs)]


def _g(x: float | None) -> str:
    return "-" if x is None else f"{x:.6g}"


def format_comparison(
    rows: Sequence[Row],
    labels: Sequence[str],
    all_rows: bool = False,
    only_some: Sequence[str] = (),
) -> str:
    """The table: every summary row, the flagged channel rows (all with ``all_rows``), and the
    channels ``only_some`` runs have."""
    n_sum = len([r for r in rows if not _is_channel(r)])
    chan = [r for r in rows if _is_channel(r)]
    flagged = sum(r.changed for r in chan)
    head = f"{'':44s}" + "".join(f" {lab[:14]:>14s}" for lab in labels)
    head += "".join(f" {'diff ' + str(i + 2):>12s}" for i in range(len(labels) - 1))
    lines = [f"runs compared with the first ({labels[0]}); * = changed", head]
    for r in rows:
        if _is_channel(r) and not (all_rows or r.changed):
            continue
        line = f"{'*' if r.changed else ' '} {r.label[:42]:42s}"
        line += "".join(f" {_g(v):>14s}" for v in r.values)
        line += "".join(f" {_g(d):>12s}" for d in r.diffs)
        lines.append(line)
    lines.append(
        f"{sum(r.changed for r in rows[:n_sum])} of {n_sum} summary figures and "
        f"{flagged} of {len(chan)} channel statistics changed"
    )
    if only_some:
        lines.append(f"not compared (not in every run): {', '.join(only_some)}")
    return "\n".join(lines)


def _is_channel(r: Row) -> bool:
    return not any(r.label == k for k, _ in SUMMARY_KEYS)


def plot_comparison(dfs: Sequence, labels: Sequence[str], patterns: Sequence[str] = ()):
    """Overlaid time series of the panels of the first run (variables every run has)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from orchestrator.plots import panels_for

    panels = []
    for p in panels_for(dfs[0], patterns):
        p.variables = [v for v in p.variables if all(v in df.columns for df in dfs[1:])]
        if p.variables:
            panels.append(p)
    if not panels:
        raise HexsimInputError("runs", "no variable to plot is in every run")
    fig, axes = plt.subplots(
        len(panels), 1, figsize=(9, 1.9 * len(panels) + 0.8), squeeze=False, sharex=True
    )
    styles = ("-", "--", ":", "-.")
    for row, p in enumerate(panels):
        ax = axes[row, 0]
        for k, (df, lab) in enumerate(zip(dfs, labels, strict=True)):
            for j, n in enumerate(p.variables):
                ax.plot(df.index.to_numpy(), df[n].to_numpy() * p.factor, color=f"C{k}",
                        ls=styles[j % len(styles)], lw=0.8, label=f"{lab}: {n}")  # fmt: skip
        ax.set_ylabel(f"{p.title} [{p.unit}]" if p.unit else p.title)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, loc="upper right", ncol=len(dfs))
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(" vs ".join(labels), fontsize=10)
    fig.tight_layout()
    return fig
