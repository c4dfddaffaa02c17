"""Build the third-party-style test FMUs of tests/orchestrator/fixtures at test time: ``counter``
(plain C, compiled with the system's C compiler against FMPy's FMI 2.0 headers) and
``typed_relay`` and ``interface_mooring`` (pythonfmu, plain ``Fmi2Slave``s without hexsim code)."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

FIXTURES = Path(__file__).parent / "fixtures"


def build_counter(dest: Path) -> Path:
    """``counter.fmu``: Integer, Boolean, String and enumeration variables; ends itself."""
    import fmpy

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("no C compiler to build the counter test FMU")
    src = FIXTURES / "counter_fmu"
    so = dest.parent / "counter.so"
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(
        [cc, "-shared", "-fPIC", "-O1", f"-I{headers}", str(src / "counter.c"), "-o", str(so)],
        check=True,
    )
    with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(src / "modelDescription.xml", "modelDescription.xml")
        z.write(so, "binaries/linux64/counter.so")
    return dest


def build_pythonfmu(script: Path, dest: Path) -> Path:
    """A plain pythonfmu FMU from ``script`` at ``dest`` (pythonfmu's own export library)."""
    from pythonfmu.builder import FmuBuilder

    out = Path(FmuBuilder.build_FMU(script, dest=dest.parent))
    if out != dest:
        out.replace(dest)
    return dest


def build_relay(dest: Path) -> Path:
    """``relay.fmu`` (pythonfmu): Integer/Boolean/String inputs to outputs."""
    return build_pythonfmu(FIXTURES / "typed_relay" / "relay.py", dest)


def build_linear_mooring(dest: Path) -> Path:
    """``linear_mooring.fmu`` (pythonfmu): only the mooring interface of docs/interfaces.md."""
    return build_pythonfmu(FIXTURES / "interface_mooring" / "linear_mooring.py", dest)
