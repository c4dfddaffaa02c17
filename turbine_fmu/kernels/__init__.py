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


def wind_sampler():
    """``hx_sample_points`` of ``wind_sample.c`` (ctypes function), or None on a platform
    without the prebuilt library."""
    if "wind" not in _loaded:
        fn = None
        folder = _PLATFORM.get((sys.platform, platform.machine().lower()))
        suffix = ".dll" if folder == "win64" else ".so"
        lib = HERE / "binaries" / (folder or "-") / f"wind_sample{suffix}"
        if folder and lib.is_file():
            fn = ctypes.CDLL(str(lib)).hx_sample_points
            fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p,
                           ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p]  # fmt: skip
            fn.restype = ctypes.c_int
        _loaded["wind"] = fn
    return _loaded["wind"]
