"""Logging setup: one place that configures hexsim's loggers for the CLI and scripts."""

from __future__ import annotations

import logging
import sys
from pathlib import Path

_FORMAT = "%(asctime)s %(levelname)-7s %(name)s: %(message)s"


def get_logger(name: str) -> logging.Logger:
    """Logger under the ``hexsim`` hierarchy (``hexsim.<name>``)."""
    return logging.getLogger(f"hexsim.{name}" if not name.startswith("hexsim") else name)


def setup_logging(level: int | str = "INFO", file: str | Path | None = None) -> logging.Logger:
    """Configure the ``hexsim`` logger once: stderr handler, optional file handler."""
    root = logging.getLogger("hexsim")
    root.setLevel(level if isinstance(level, int) else level.upper())
    for h in list(root.handlers):
        root.removeHandler(h)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(_FORMAT, datefmt="%H:%M:%S"))
    root.addHandler(handler)
    if file is not None:
        fh = logging.FileHandler(file)
        fh.setFormatter(logging.Formatter(_FORMAT))
        root.addHandler(fh)
    root.propagate = False
    return root
