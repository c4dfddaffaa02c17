"""hexsim's cache folder: ``$HEXSIM_CACHE_DIR`` or ``~/.cache/hexsim``, one sub-folder per kind.

Each cache entry is sealed with its content hash (:func:`seal` writes ``<file>.sha256``) and
checked on load (:func:`verify`): an entry edited by hand, damaged, or written without a hash is
not used — the caller recomputes it, with a warning.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from hexsim_common.logs import get_logger

log = get_logger("cache")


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
