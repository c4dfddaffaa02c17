"""CLI subcommands for looking at results: ``plot``, ``compare`` and ``export``.

Each reads a hexsim result (.h5) or an OpenFAST output (.out/.outb).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def _plot(args: argparse.Namespace) -> int:
    from orchestrator.openfast import load_run
    from orchestrator.plots import plot_result, save_figure

    df = load_run(args.file)
    out = Path(args.out or Path(args.file).with_suffix(".png"))
    fig = plot_result(df, args.variables, with_psd=args.psd)
    save_figure(fig, out, title=f"hexsim plot of {args.file}")
    print(f"plot: {out}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    import json

    from orchestrator.compare import (
        channels_not_in_all,
        compare_frames,
        format_comparison,
        plot_comparison,
    )
    from orchestrator.openfast import load_run
    from orchestrator.plots import save_figure

    dfs = [load_run(f) for f in args.files]
    labels = [Path(f).stem for f in args.files]
    if len(set(labels)) < len(labels):
        labels = [str(f) for f in args.files]
    rows = compare_frames(dfs, rtol=args.rtol)
    if args.json:
        print(json.dumps([r.__dict__ for r in rows], indent=1))
    else:
        print(format_comparison(rows, labels, args.all, channels_not_in_all(dfs)))
    if args.out:
        fig = plot_comparison(dfs, labels, args.var or ())
        save_figure(fig, args.out, title=" vs ".join(labels))
        print(f"plot: {args.out}")
    return 1 if any(r.changed for r in rows) else 0


def _export(args: argparse.Namespace) -> int:
    from hexsim_common.errors import HexsimInputError
    from orchestrator.openfast import load_run, write_openfast

    out = Path(args.out)
    suffix = out.suffix.lower()
    if suffix == ".csv":
        from orchestrator.results import export_csv

        load_run(args.file)  # a clear error for a missing or foreign file
        export_csv(args.file, out)
    elif suffix in (".out", ".outb"):
        write_openfast(load_run(args.file), out)
    else:
        raise HexsimInputError(str(out), "export to .outb, .out (OpenFAST) or .csv")
    print(f"exported: {out}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plot", help="plot a result: time series with units, optional PSD")
    p.add_argument("file", help="result HDF5 file, or an OpenFAST .out/.outb")
    p.add_argument("variables", nargs="*", help="variables or globs (default: the usual panels)")
    p.add_argument("--psd", action="store_true", help="add a power spectral density panel")
    p.add_argument("--out", help="FILE.png, .svg, .pdf or .html (default: the result's name .png)")
    p.set_defaults(func=_plot)

    p = sub.add_parser(
        "compare",
        help="compare runs: table of differences from the first (exit 1 if any changed)",
    )
    p.add_argument("files", nargs="+", help="two or more results (.h5, or OpenFAST .out/.outb)")
    p.add_argument("--rtol", type=float, default=1e-3, help="relative change flagged (1e-3)")
    p.add_argument("--all", action="store_true", help="list every channel, not only changed ones")
    p.add_argument("--json", action="store_true", help="machine-readable rows")
    p.add_argument("--out", help="overlaid time series to FILE.png/.svg/.pdf/.html")
    p.add_argument("--var", action="append", help="variable or glob to overlay (repeatable)")
    p.set_defaults(func=_compare)

    p = sub.add_parser("export", help="export a result for OpenFAST's viewers (.outb/.out) or CSV")
    p.add_argument("file", help="result HDF5 file")
    p.add_argument("--out", required=True, help="FILE.outb, FILE.out or FILE.csv")
    p.set_defaults(func=_export)
