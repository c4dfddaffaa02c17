"""The turbine FMU's compiled kernels: C sources here, built by ``build.py``, prebuilt per FMI
platform under ``binaries/<platform>/`` (Linux x86-64 tested). Without a library for the
platform the callers use their plain-Python versions (the same numbers)."""

from __future__ import annotations

import ctypes
import platform
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
_PLATFORM = {("linux", "x86_64"): "linux64", ("win32", "amd64"): "win64"}
_loaded: dict[str, object] = {}


def _load(name: str, symbol: str, argtypes: list, restype):
    """``symbol`` of the prebuilt library ``name`` (ctypes function), or None on a platform
    without it."""
    if name not in _loaded:
        fn = None
        folder = _PLATFORM.get((sys.platform, platform.machine().lower()))
        suffix = ".dll" if folder == "win64" else ".so"
        lib = HERE / "binaries" / (folder or "-") / f"{name}{suffix}"
        if folder and lib.is_file():
            fn = getattr(ctypes.CDLL(str(lib)), symbol)
            fn.argtypes, fn.restype = argtypes, restype
        _loaded[name] = fn
    return _loaded[name]


def wind_sampler():
    """``hx_sample_points`` of ``wind_sample.c``, or None (no library for this platform)."""
    p = ctypes.c_void_p
    return _load("wind_sample", "hx_sample_points", [p, p, ctypes.c_double, p, p, ctypes.c_long, p],
                 ctypes.c_int)  # fmt: skip


def tower_stepper():
    """``hx_tower_step`` of ``tower_modes.c``, or None (no library for this platform)."""
    p = ctypes.c_void_p
    return _load("tower_modes", "hx_tower_step", [p, ctypes.c_long, p, p, p], None)
