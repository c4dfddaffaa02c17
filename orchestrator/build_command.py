"""``hexsim build-fmus``: build the three FMUs and the SSP system file into ``fmus/``."""

from __future__ import annotations

import argparse

from orchestrator.cli import not_done


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "build-fmus", help="build hydro.fmu, turbine.fmu, mooring.fmu and the SSP file"
    )
    p.add_argument("--out", default="fmus", help="output folder (default: fmus)")
    p.add_argument(
        "--only",
        choices=["hydro", "turbine", "mooring"],
        action="append",
        help="build only these FMUs (repeatable)",
    )
    p.set_defaults(func=not_done("build-fmus", "issue 7, orchestrator"))
