"""CLI subcommands of the studies: ``study NAME`` and ``report``.

``STUDIES`` maps a study name to ``"module:function"``; the function takes the remaining
command-line arguments (a list of str) and returns an exit code, so each study owns its options.
"""

from __future__ import annotations

import argparse
import importlib
import sys

STUDIES: dict[str, str] = {
    "power-curve": "orchestrator.studies.power_curve:main",
    "headings": "orchestrator.studies.headings:main",
    "flap-pitch": "orchestrator.studies.flap_pitch:main",
    "wave-aep": "orchestrator.studies.wave_aep:main",
    "sensitivity": "orchestrator.studies.sensitivity:main",
    "stability": "orchestrator.studies.stability:main",
    "demo": "orchestrator.studies.demo:main",  # engine check: forced damped oscillators
    "co-design": "fastmode.codesign:main",  # fast mode: PTO damping and controller gains
}


def _run_study(args: argparse.Namespace) -> int:
    target = STUDIES.get(args.name)
    if target is None:
        known = ", ".join(sorted(STUDIES)) or "none yet"
        print(
            f"hexsim study: unknown or not yet available study {args.name!r} (available: {known})",
            file=sys.stderr,
        )
        return 3
    module, func = target.split(":")
    return int(getattr(importlib.import_module(module), func)(args.study_args) or 0)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("study", help="run one of the paper's studies (NAME --help for its options)")
    p.add_argument(
        "name", help="headings, flap-pitch, power-curve, wave-aep, sensitivity, stability"
    )
    p.add_argument("study_args", nargs=argparse.REMAINDER, help="options of the study")
    p.set_defaults(func=_run_study)

    p = sub.add_parser("report", help="gather every study's figures and tables into HTML/Markdown")
    p.add_argument("--results", default="results", help="folder holding the studies' results")
    p.add_argument("--out", default="results/report", help="output folder")
    p.set_defaults(func=_report)


def _report(args: argparse.Namespace) -> int:
    from orchestrator.studies.report import report_command

    return report_command(args)
