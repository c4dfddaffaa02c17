"""``hexsim --version [RESULT]``: the package's version, and what a result was made with."""

from __future__ import annotations

import argparse
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from hexsim_common.errors import HexsimInputError


def package_version() -> str:
    """The installed hexsim distribution's version ("unknown" when run from a bare checkout)."""
    try:
        return version("hexsim")
    except PackageNotFoundError:
        return "unknown"


def version_text(result: str | Path | None = None) -> str:
    """hexsim's version; with a result file, its software versions and FMU GUIDs per component."""
    lines = [f"hexsim {package_version()}"]
    if result is None:
        return "\n".join(lines)
    from orchestrator.results import read_meta

    path = Path(result)
    if not path.is_file():
        raise HexsimInputError(str(path), "no such result file")
    try:
        meta = read_meta(path)
    except OSError as exc:
        raise HexsimInputError(str(path), f"not a hexsim result file ({exc})") from exc
    lines.append(f"{path}: made {meta.get('created', '?')}")
    for name, v in meta.get("software", {}).items():
        lines.append(f"  {name:12s} {v}")
    for comp, guid in meta.get("fmu_guids", {}).items():
        lines.append(f"  FMU {comp:8s} guid {guid}")
    return "\n".join(lines)


def print_version(args: argparse.Namespace) -> int:
    """CLI handler of ``--version``."""
    print(version_text(args.version or None))
    return 0
