"""``hexsim build-fmus``: build the three FMUs and the SSP system file into ``fmus/``."""

from __future__ import annotations

import argparse


def _build(args: argparse.Namespace) -> int:
    from orchestrator.hexplatform import build_all

    ssp = build_all(args.out, only=args.only)
    print(f"system: {ssp}" if ssp else f"built {', '.join(args.only or [])} into {args.out}")
    return 0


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
    p.set_defaults(func=_build)
