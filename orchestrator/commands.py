"""CLI subcommands of the master: ``run`` and ``summary``."""

from __future__ import annotations

import argparse

from orchestrator.cli import not_done


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a coupled scenario (built-in name or TOML file)")
    p.add_argument("scenario", help="still-water, baseline-0deg, baseline-60deg, or a TOML file")
    p.add_argument("--out", help="result HDF5 file")
    p.add_argument("--duration", type=float, help="override the duration [s]")
    p.add_argument("--dt", type=float, help="override the communication step [s]")
    p.set_defaults(func=not_done("run", "issue 7, orchestrator"))

    p = sub.add_parser("summary", help="summarise a result file")
    p.add_argument("file", help="result HDF5 file")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=not_done("summary", "issue 7, orchestrator"))
