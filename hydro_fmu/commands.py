"""CLI subcommands of the platform model: ``design``, ``stability``, ``hydro-db``."""

from __future__ import annotations

import argparse

from orchestrator.cli import not_done


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("design", help="print a design's derived properties")
    p.add_argument("file", nargs="?", help="design TOML (default: the baseline)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=not_done("design", "issue 3, platform model"))

    p = sub.add_parser("stability", help="run one of the hydrostatic stability studies")
    p.add_argument("study", help="a, b, c or d (see --help of each)")
    p.set_defaults(func=not_done("stability", "issue 3, platform model"))

    p = sub.add_parser("hydro-db", help="compute (or fetch from cache) the BEM hydro database")
    p.add_argument("--design", help="design TOML (default: the baseline)")
    p.add_argument("--resolution", choices=["coarse", "default", "fine"], default="default")
    p.add_argument("--out", help="output BEMIO-layout HDF5 file")
    p.set_defaults(func=not_done("hydro-db", "issue 3, platform model"))
