"""Compile the turbine's wind sampler: ``python -m turbine_fmu.kernels.build [--cc CC] [--out F]``.

Linux (tested, gcc 12; the result is the prebuilt ``binaries/linux64/wind_sample.so``)::

    gcc -std=c11 -O2 -Wall -Wextra -ffp-contract=off -fPIC -shared -fvisibility=hidden \
        -o binaries/linux64/wind_sample.so wind_sample.c

Windows (the same source; not built or tested here): MSVC ``cl /O2 /fp:precise /LD
wind_sample.c /Fe:binaries\\win64\\wind_sample.dll``, or mingw-w64 ``--cc
x86_64-w64-mingw32-gcc``. Without a library for the platform the FMU samples the wind in Python
(the same numbers, slower). ``-ffp-contract=off``: no fused multiply-adds, so the arithmetic is
the Python sampler's to the bit.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "wind_sample.c"
LIBRARY = {"linux64": "wind_sample.so", "win64": "wind_sample.dll"}


def command(cc: str, out: Path) -> list[str]:
    """The compiler command line for ``cc`` (gcc/clang, mingw, or MSVC's cl) writing ``out``."""
    if Path(cc).name.lower() in ("cl", "cl.exe"):
        return [cc, "/nologo", "/O2", "/fp:precise", "/LD", str(SOURCE), f"/Fe:{out}"]
    flags = ["-std=c11", "-O2", "-Wall", "-Wextra", "-ffp-contract=off", "-shared", "-o",
             str(out), str(SOURCE)]  # fmt: skip
    if "mingw" in cc or out.suffix == ".dll":
        return [cc, *flags]
    return [cc, "-fPIC", "-fvisibility=hidden", *flags]


def build(cc: str = "gcc", out: Path | None = None) -> Path:
    """Compile the sampler; returns the library path (default: the prebuilt one's place)."""
    if out is None:
        platform = "win64" if ("mingw" in cc or Path(cc).stem.lower() == "cl") else "linux64"
        out = HERE / "binaries" / platform / LIBRARY[platform]
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(command(cc, out), check=True)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cc", default="gcc", help="compiler: gcc, clang, x86_64-w64-mingw32-gcc, cl")
    p.add_argument("--out", type=Path, help="output library (default: binaries/<platform>/)")
    a = p.parse_args(argv)
    print(build(a.cc, a.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
