"""Command-line options every study shares, and the run → aggregate → manifest sequence."""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from orchestrator.studies.engine import (
    Case,
    CaseFunction,
    StudyRun,
    aggregate,
    run_study,
    write_manifest,
)


def add_engine_options(
    p: argparse.ArgumentParser,
    default_out: str,
    duration: float | None = None,
    resolution: str = "default",
) -> None:
    """--out, --workers, --scheduler, --duration, --resolution, --preset, --no-progress."""
    from orchestrator.presets import DEFAULT_PRESET, PRESETS

    p.add_argument("--out", default=default_out, help=f"result folder (default {default_out})")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: one per core; 0 = in this process, no Dask)",
    )
    p.add_argument("--scheduler", default=None, help="address of an existing Dask scheduler")
    if duration is not None:
        p.add_argument(
            "--duration", type=float, default=duration, help=f"run length [s] (default {duration})"
        )
    p.add_argument(
        "--resolution",
        choices=("coarse", "default"),
        default=resolution,
        help=f"BEM mesh resolution of a design's hydro database (default {resolution})",
    )
    p.add_argument(
        "--memory-limit", default="3GiB", help="per local worker (default 3GiB; 0: no limit)"
    )
    p.add_argument(
        "--preset",
        choices=tuple(PRESETS),
        default=DEFAULT_PRESET,
        help="modelling choices of the coupled cases (orchestrator.presets; default: default)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--post-only",
        action="store_true",
        help="only redo the figures from the existing table (no cases run, no FMU build)",
    )


def post_only(study: str, args: argparse.Namespace, post: Callable) -> int:
    """Redo figures and derived figures from ``<out>/<study>.csv``; update ``study.json``."""
    import json

    import pandas as pd

    from hexsim_common.errors import HexsimInputError

    out = Path(args.out)
    csv = out / f"{study}.csv"
    if not csv.exists():
        raise HexsimInputError("--post-only", f"no table {csv}: run the study first")
    table = pd.read_csv(csv, keep_default_na=True)
    table["error"] = table["error"].fillna("")
    manifest = out / "study.json"
    rec = json.loads(manifest.read_text()) if manifest.exists() else {"study": study}
    rec.setdefault("n_cases", int(len(table)))
    rec.setdefault("n_ok", int((table["status"] == "ok").sum()))
    rec.setdefault("n_failed", int((table["status"] == "error").sum()))
    rec.setdefault("table_csv", csv.name)
    rec.update(dict(post(table, out) or {}))
    manifest.write_text(json.dumps(rec, indent=2, default=float) + "\n")
    print(f"{study}: figures redone from {csv}", file=sys.stderr)
    return 0


def with_system(cases: Sequence[Case], func: Callable | None = None, only=None):
    """Build the FMUs once; the case function bound to the system, cases keyed by its id.

    ``only(case) -> bool`` selects the cases that run the coupled system (default: all).
    """
    import functools

    from orchestrator.studies.cases import prepare_system, run_case

    path, system_id = prepare_system()
    bound = functools.partial(func or run_case, system=path)
    out = [
        Case(c.study, {**c.inputs, "system_id": system_id}, c.label)
        if only is None or only(c)
        else c
        for c in cases
    ]
    return out, bound, path


def with_preset(cases: Sequence[Case], preset: str | None) -> list[Case]:
    """The cases with ``preset`` set in each coupled case's scenario (unless it names its own);
    the default preset leaves them as they are (and their keys unchanged)."""
    from orchestrator.presets import DEFAULT_PRESET

    if not preset or preset == DEFAULT_PRESET:
        return list(cases)
    out = []
    for c in cases:
        scen = c.inputs.get("scenario")
        if isinstance(scen, dict) and "preset" not in scen:
            c = Case(c.study, {**c.inputs, "scenario": {**scen, "preset": preset}}, c.label)
        out.append(c)
    return out


def run_and_aggregate(
    study: str,
    cases: Sequence[Case],
    func: CaseFunction,
    args: argparse.Namespace,
    settings: Mapping[str, Any],
    post: Callable[[Any, Path], Mapping[str, Any] | None] | None = None,
) -> tuple[StudyRun, Any]:
    """Run the missing cases, write the table, post-process (figures), write ``study.json``.

    ``post(table, out)`` makes the figures and returns derived figures (e.g. AEP) for the manifest.
    """
    out = Path(args.out)
    cases = with_preset(cases, getattr(args, "preset", None))
    run = run_study(
        study,
        cases,
        func,
        out,
        n_workers=args.workers,
        scheduler=args.scheduler,
        progress=not getattr(args, "no_progress", False),
        memory_limit=getattr(args, "memory_limit", "3GiB"),
    )
    table = aggregate(study, cases, out)
    extra = dict(post(table, out) or {}) if post is not None and run.n_ok else {}
    argv0 = Path(sys.argv[0]).name if sys.argv else ""
    if argv0 in ("hexsim", "cli.py", "__main__.py") and len(sys.argv) > 1:
        extra.setdefault("command", shlex.join(["hexsim", *sys.argv[1:]]))
    write_manifest(out, study, settings, run, extra)
    print(
        f"{study}: {run.n_cases} cases ({len(run.skipped)} already done, {len(run.ran)} run, "
        f"{len(run.failed)} failed) -> {out / (study + '.csv')}",
        file=sys.stderr,
    )
    return run, table
