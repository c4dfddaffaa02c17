"""Readers for OpenFAST AeroDyn v15 rotor files: the main file, the blade file, airfoil polars.

Only what a steady blade-element-momentum solve needs is read: the blade's span stations (span,
twist, chord, airfoil index), the airfoil file list and each airfoil's first Cl/Cd/Cm table.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hexsim_common.errors import HexsimInputError


@dataclass
class Polar:
    """One airfoil's static polar: angle of attack [rad] and coefficients."""

    name: str
    alpha: np.ndarray
    cl: np.ndarray
    cd: np.ndarray


@dataclass
class Blade:
    """Blade stations along the span from the blade root (m), twist [rad], chord [m], airfoil."""

    span: np.ndarray
    twist: np.ndarray
    chord: np.ndarray
    airfoil_id: np.ndarray  # 0-based index into the polar list


def _lines(path: Path) -> list[str]:
    if not path.is_file():
        raise HexsimInputError(str(path), "file not found")
    return path.read_text(errors="replace").splitlines()


def _value(lines: list[str], key: str, path: Path) -> str:
    for ln in lines:
        parts = ln.split()
        if len(parts) >= 2 and parts[1] == key:
            return parts[0]
    raise HexsimInputError(str(path), f"keyword {key} not found")


def read_blade(path: str | Path) -> Blade:
    """Read an AeroDyn v15 blade file (``NumBlNds`` then a table of BlSpn ... BlAFID)."""
    path = Path(path)
    lines = _lines(path)
    n = int(_value(lines, "NumBlNds", path))
    start = next(i for i, ln in enumerate(lines) if "NumBlNds" in ln) + 3
    rows = []
    for ln in lines[start:]:
        parts = ln.split()
        if not parts or parts[0].startswith("!"):
            continue
        try:
            rows.append([float(p) for p in parts[:7]])
        except ValueError:
            break
        if len(rows) == n:
            break
    if len(rows) != n:
        raise HexsimInputError(str(path), f"expected {n} blade nodes, read {len(rows)}")
    a = np.array(rows)
    return Blade(
        span=a[:, 0], twist=np.radians(a[:, 4]), chord=a[:, 5], airfoil_id=a[:, 6].astype(int) - 1
    )


def read_polar(path: str | Path) -> Polar:
    """Read the first table (alpha [deg], Cl, Cd) of an AeroDyn airfoil file."""
    path = Path(path)
    lines = _lines(path)
    idx = next((i for i, ln in enumerate(lines) if "NumAlf" in ln), None)
    if idx is None:
        raise HexsimInputError(str(path), "keyword NumAlf not found")
    n = int(lines[idx].split()[0])
    rows = []
    for ln in lines[idx + 1 :]:
        parts = ln.split()
        if not parts or parts[0].startswith("!"):
            continue
        rows.append([float(p) for p in parts[:3]])
        if len(rows) == n:
            break
    a = np.array(rows)
    return Polar(path.stem, np.radians(a[:, 0]), a[:, 1], a[:, 2])


def read_aerodyn(main_file: str | Path) -> tuple[Blade, list[Polar]]:
    """Read a rotor from an AeroDyn v15 main file: its first blade file and its airfoils."""
    main_file = Path(main_file)
    lines = _lines(main_file)
    n_af = int(_value(lines, "NumAFfiles", main_file))
    i0 = next(i for i, ln in enumerate(lines) if "AFNames" in ln)
    names = [lines[i0 + k].split()[0].strip('"') for k in range(n_af)]
    blade_name = next(
        ln.split()[0].strip('"') for ln in lines if "ADBlFile(1)" in ln or "ADBlFile1" in ln
    )
    polars = [read_polar(main_file.parent / nm) for nm in names]
    blade = read_blade(main_file.parent / blade_name)
    if blade.airfoil_id.max() >= len(polars) or blade.airfoil_id.min() < 0:
        raise HexsimInputError(str(main_file), "blade airfoil index outside the airfoil list")
    return blade, polars
