"""hexsim's cache folder: ``$HEXSIM_CACHE_DIR`` or ``~/.cache/hexsim``, one sub-folder per kind."""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir(kind: str) -> Path:
    """The cache sub-folder ``kind`` (``hydro``, ``mooring``), created on demand."""
    root = os.environ.get("HEXSIM_CACHE_DIR")
    base = Path(root) if root else Path.home() / ".cache" / "hexsim"
    path = base / kind
    path.mkdir(parents=True, exist_ok=True)
    return path
