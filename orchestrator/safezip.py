"""Safe unpacking of FMU and SSP archives: no entry may land outside its target folder.

A zip entry named ``../x``, ``/etc/x``, ``C:\\x`` or a symbolic link could write anywhere
("zip slip"). :func:`check_archive` refuses such archives, listing every bad entry;
:func:`safe_extract` checks, then extracts.
"""

from __future__ import annotations

import stat
import zipfile
from pathlib import Path, PurePosixPath

from hexsim_common.errors import HexsimInputError


def _entry_problem(info: zipfile.ZipInfo, root: Path) -> str | None:
    name = info.filename
    if "\\" in name:
        return "contains a backslash"
    if name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        return "is an absolute path"
    if ".." in PurePosixPath(name).parts:
        return "climbs out with '..'"
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        return "is a symbolic link"
    target = (root / name).resolve()
    if target != root and root not in target.parents:
        return "lands outside the target folder"
    return None


def check_archive(path: str | Path, dest: str | Path | None = None) -> None:
    """Raise :class:`HexsimInputError` naming every entry of ``path`` that would escape ``dest``."""
    path = Path(path)
    root = Path(dest or path.parent / "_check").resolve()
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, FileNotFoundError, IsADirectoryError) as exc:
        raise HexsimInputError(str(path), f"not a readable zip archive ({exc})") from None
    with zf:
        bad = []
        for info in zf.infolist():
            problem = _entry_problem(info, root)
            if problem:
                bad.append(f"entry {info.filename!r} {problem}")
    if bad:
        raise HexsimInputError(str(path), "unsafe archive, refused: " + "; ".join(bad))


def safe_extract(path: str | Path, dest: str | Path) -> Path:
    """Extract the zip ``path`` into ``dest`` (created) after :func:`check_archive`."""
    dest = Path(dest).resolve()
    dest.mkdir(parents=True, exist_ok=True)
    check_archive(path, dest)
    with zipfile.ZipFile(path) as zf:
        zf.extractall(dest)
    return dest
