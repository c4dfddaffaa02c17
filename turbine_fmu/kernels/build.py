"""Compile the turbine's kernels: ``python -m turbine_fmu.kernels.build [--cc CC] [--out DIR]``.

One library per source (``wind_sample.c``, ``tower_modes.c``). Linux (tested, gcc 12; the
results are the prebuilt ``binaries/linux64/<name>.so``), per source::

    gcc -std=c11 -O2 -Wall -Wextra -ffp-contract=off -fPIC -shared -fvisibility=hidden \
        -o binaries/linux64/wind_sample.so wind_sample.c

Windows (the same sources; not built or tested here): MSVC ``cl /O2 /fp:precise /LD
wind_sample.c /Fe:binaries\\win64\\wind_sample.dll``, or mingw-w64 ``--cc
x86_64-w64-mingw32-gcc``. Without a library for the platform the FMU runs the Python versions
(the same numbers, slower). ``-ffp-contract=off``: no fused multiply-adds, so the arithmetic is
the Python versions' to the bit.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from fmu_packaging.runtime.build import command, platform_of

HERE = Path(__file__).resolve().parent
NAMES = ("wind_sample", "tower_modes")
SUFFIX = {"linux64": ".so", "win64": ".dll"}


def build(cc: str = "gcc", out: Path | None = None, names=NAMES) -> dict[str, Path]:
    """Compile the kernels ``names`` into the folder ``out`` (default: the prebuilt ones'
    place); {name: library path}. The compiler lines are the FMI runtime's
    (:func:`fmu_packaging.runtime.build.command`), with exact floating point and no libdl."""
    platform = platform_of(cc)
    out = out or HERE / "binaries" / platform
    out.mkdir(parents=True, exist_ok=True)
    libs = {}
    for name in names:
        libs[name] = out / f"{name}{SUFFIX[platform]}"
        line = command(cc, libs[name], HERE / f"{name}.c", exact_fp=True, libdl=False)
        subprocess.run(line, check=True)
    return libs


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cc", default="gcc", help="compiler: gcc, clang, x86_64-w64-mingw32-gcc, cl")
    p.add_argument("--out", type=Path, help="output folder (default: binaries/<platform>/)")
    a = p.parse_args(argv)
    for lib in build(a.cc, a.out).values():
        print(lib)
    return 0


if __name__ == "__main__":
    sys.exit(main())
