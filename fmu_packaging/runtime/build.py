"""Compile hexsim's FMI runtime: ``python -m fmu_packaging.runtime.build [--out DIR] [--cc CC]``.

Linux (tested, gcc; the result is the prebuilt ``binaries/linux64/hexsim_fmi2.so``)::

    gcc -std=c11 -O2 -Wall -Wextra -fPIC -shared -fvisibility=hidden \
        -o binaries/linux64/hexsim_fmi2.so hexsim_fmi2.c -Wl,--no-as-needed -l:libdl.so.2

Windows (same source; compiles with mingw-w64 gcc 12, never run on Windows). MSVC from a
"x64 Native Tools" prompt::

    cl /O2 /LD hexsim_fmi2.c /Fe:binaries\\win64\\hexsim_fmi2.dll

or mingw-w64 (also as a cross-compiler on Linux: ``--cc x86_64-w64-mingw32-gcc``)::

    x86_64-w64-mingw32-gcc -O2 -shared -o binaries/win64/hexsim_fmi2.dll hexsim_fmi2.c

No Python headers or libpython are needed at build time: the library looks the CPython C API
up at run time (see README.md). The platform folder follows FMI 2.0 (linux64, win64).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "hexsim_fmi2.c"


def platform_of(cc: str) -> str:
    """The FMI platform folder a compiler builds for: win64 (mingw, MSVC's cl) or linux64."""
    return "win64" if ("mingw" in cc or Path(cc).stem.lower() == "cl") else "linux64"


def command(cc: str, out: Path, source: Path = SOURCE, *, exact_fp: bool = False,
            libdl: bool = True) -> list[str]:  # fmt: skip
    """The compiler command line for ``cc`` (gcc/clang, mingw, or MSVC's cl): ``source`` ->
    the shared library ``out``. ``exact_fp``: no fused multiply-adds or reassociation (the
    arithmetic of the source as written); ``libdl``: link libdl (Linux; the runtime's dlopen)."""
    if Path(cc).name.lower() in ("cl", "cl.exe"):
        return [cc, "/nologo", "/O2", *(["/fp:precise"] if exact_fp else []), "/LD", str(source),
                f"/Fe:{out}"]  # fmt: skip
    flags = ["-std=c11", "-O2", "-Wall", "-Wextra", *(["-ffp-contract=off"] if exact_fp else []),
             "-shared", "-o", str(out), str(source)]  # fmt: skip
    if "mingw" in cc or out.suffix == ".dll":
        return [cc, *flags]
    link = ["-Wl,--no-as-needed", "-l:libdl.so.2"] if libdl else []
    return [cc, "-fPIC", "-fvisibility=hidden", *flags, *link]


def build(cc: str = "gcc", out: Path | None = None, platform: str | None = None) -> Path:
    """Compile the runtime; returns the library path (default: the prebuilt one's place)."""
    platform = platform or platform_of(cc)
    if out is None:
        name = "hexsim_fmi2.dll" if platform == "win64" else "hexsim_fmi2.so"
        out = HERE / "binaries" / platform / name
    out.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(command(cc, out), check=True)
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cc", default="gcc", help="compiler: gcc, clang, x86_64-w64-mingw32-gcc, cl")
    p.add_argument("--out", type=Path, help="output library (default: binaries/<platform>/)")
    p.add_argument("--platform", choices=["linux64", "win64"], help="FMI platform folder")
    a = p.parse_args(argv)
    print(build(a.cc, a.out, a.platform))
    return 0


if __name__ == "__main__":
    sys.exit(main())
