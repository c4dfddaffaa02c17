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
    built = fmus_in_system(meta.get("system_file", ""))
    for comp, guid in meta.get("fmu_guids", {}).items():
        line = f"  FMU {comp:8s} guid {guid}"
        info = built.get(comp)
        if info and info.get("guid") == guid:
            line += (f" in {meta['system_file']} ({info.get('generationTool', '?')}, built "
                     f"{info.get('generationDateAndTime', '?')})")  # fmt: skip
        elif info:
            line += f" (rebuilt since: {meta['system_file']} now holds {info.get('guid')})"
        lines.append(line)
    return "\n".join(lines)


def fmus_in_system(ssp: str | Path) -> dict[str, dict[str, str]]:
    """modelDescription attributes (guid, generationTool, ...) of each ``resources/<name>.fmu`` in
    an SSP file; empty if the file is gone or unreadable."""
    import io
    import xml.etree.ElementTree as ET
    import zipfile

    out: dict[str, dict[str, str]] = {}
    if not ssp or not Path(ssp).is_file():
        return out
    try:
        with zipfile.ZipFile(ssp) as z:
            for name in z.namelist():
                if name.startswith("resources/") and name.endswith(".fmu"):
                    with zipfile.ZipFile(io.BytesIO(z.read(name))) as fmu:
                        root = ET.fromstring(fmu.read("modelDescription.xml"))
                    out[Path(name).stem] = dict(root.attrib)
    except (zipfile.BadZipFile, KeyError, ET.ParseError, OSError):
        return {}
    return out


def print_version(args: argparse.Namespace) -> int:
    """CLI handler of ``--version``."""
    print(version_text(args.version or None))
    return 0
