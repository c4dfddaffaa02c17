"""hexsim's cache folder: ``$HEXSIM_CACHE_DIR`` or ``~/.cache/hexsim``, one sub-folder per kind.

Each cache entry is sealed with its content hash (:func:`seal` writes ``<file>.sha256``) and
checked on load (:func:`verify`): an entry edited by hand, damaged, or written without a hash is
not used — the caller recomputes it, with a warning.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from hexsim_common.logs import get_logger

log = get_logger("cache")
T = TypeVar("T")


def cache_dir(kind: str) -> Path:
    """The cache sub-folder ``kind`` (``hydro``, ``mooring``), created on demand."""
    root = os.environ.get("HEXSIM_CACHE_DIR")
    base = Path(root) if root else Path.home() / ".cache" / "hexsim"
    path = base / kind
    path.mkdir(parents=True, exist_ok=True)
    return path


def file_digest(path: str | Path) -> str:
    """SHA-256 hex digest of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def digest_path(path: str | Path) -> Path:
    """The sidecar ``<file>.sha256`` holding a cache entry's content hash."""
    path = Path(path)
    return path.with_name(path.name + ".sha256")


def seal(path: str | Path, final: str | Path | None = None) -> None:
    """Write the content hash of ``path`` beside ``final`` (default: beside ``path``).

    Seal a temporary file with ``final`` = its future name before renaming it into place.
    """
    side = digest_path(final or path)
    tmp = side.with_name(f".{side.name}.tmp{os.getpid()}")
    tmp.write_text(file_digest(path) + "\n")
    os.replace(tmp, side)


def verify(path: str | Path) -> bool:
    """True if ``path`` matches its sealed content hash; else a warning and False."""
    path = Path(path)
    side = digest_path(path)
    try:
        want = side.read_text().strip()
    except OSError:
        log.warning("cache entry %s has no content hash: not used, recomputed", path)
        return False
    if file_digest(path) != want:
        log.warning("cache entry %s does not match its content hash: not used, recomputed", path)
        return False
    return True


def write_sealed(path: str | Path, write: Callable[[Path], object]) -> Path:
    """A cache entry written safely: ``write(tmp)`` to a temporary name beside ``path``, sealed
    with its content hash, then renamed into place (a crash leaves no half-written entry)."""
    path = Path(path)
    tmp = path.with_suffix(f".tmp{os.getpid()}{path.suffix}")
    write(tmp)
    seal(tmp, path)
    os.replace(tmp, path)
    return path


def read_verified(path: str | Path, read: Callable[[Path], T]) -> T | None:
    """``read(path)`` of a cache entry, or None when it is absent, does not match its sealed
    hash (with a warning) or cannot be read."""
    path = Path(path)
    if not path.exists() or not verify(path):
        return None
    try:
        return read(path)
    except (OSError, KeyError, ValueError):
        return None
