"""Rotor performance tables Cp, Ct, Cq over tip-speed ratio x blade pitch (ROSCO's text format).

:func:`read_tables` / :func:`write_tables` use the layout of ROSCO's ``Cp_Ct_Cq.*.txt`` (pitch in
degrees as columns, TSR as rows), so ROSCO's own files can be read too. :class:`RotorTables`
interpolates bilinearly on the uniform grid with plain-Python scalar arithmetic: one look-up costs
about a microsecond, which keeps the FMU's step lean; :meth:`RotorTables.lookup_many` does the same
arithmetic on numpy arrays (bit-identical values) for the controller tuning's sweeps.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hexsim_common.errors import HexsimInputError

DATA = Path(__file__).resolve().parent / "data"
DEFAULT_TABLES = DATA / "Cp_Ct_Cq.NREL5MW.hexsim.txt"
_CHUNK = 4096  # elements per block in RotorTables.lookup_many


@dataclass
class PerformanceTables:
    """Cp, Ct, Cq of shape (n_tsr, n_pitch); pitch in rad."""

    tsr: np.ndarray
    pitch: np.ndarray
    cp: np.ndarray
    ct: np.ndarray
    cq: np.ndarray


def write_tables(path: str | Path, t: PerformanceTables, title: str = "NREL-5MW") -> Path:
    """Write tables in ROSCO's ``Cp_Ct_Cq`` text layout."""
    path = Path(path)

    def mat(a: np.ndarray) -> str:
        return "\n".join("   ".join(f"{v:.6f}" for v in row) for row in a)

    pd = np.degrees(t.pitch)
    txt = (
        f"# ----- Rotor performance tables for the {title} wind turbine ----- \n"
        "# ------------ Written by hexsim (python -m turbine_fmu.make_tables) ------------ \n\n"
        f"# Pitch angle vector, {pd.size} entries - x axis (matrix columns) (deg)\n"
        + "   ".join(f"{v:.4f}" for v in pd)
        + f"\n# TSR vector, {t.tsr.size} entries - y axis (matrix rows) (-)\n"
        + "   ".join(f"{v:.4f}" for v in t.tsr)
        + "\n# Wind speed vector - z axis (m/s)\n11.4\n\n"
        + f"# Power coefficient\n\n{mat(t.cp)}\n\n\n"
        + f"#  Thrust coefficient\n\n{mat(t.ct)}\n\n\n"
        + f"# Torque coefficient\n\n{mat(t.cq)}\n"
    )
    path.write_text(txt)
    return path


def read_tables(path: str | Path) -> PerformanceTables:
    """Read a ``Cp_Ct_Cq`` text file (ROSCO layout)."""
    path = Path(path)
    if not path.is_file():
        raise HexsimInputError(str(path), "performance table file not found")
    rows = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    try:
        pitch = np.radians([float(v) for v in rows[0].split()])
        tsr = np.array([float(v) for v in rows[1].split()])
        data = np.array([[float(v) for v in r.split()] for r in rows[3:]])
    except (ValueError, IndexError):
        raise HexsimInputError(str(path), "not a Cp/Ct/Cq table in ROSCO's layout") from None
    n = tsr.size
    if data.shape != (3 * n, pitch.size):
        raise HexsimInputError(
            str(path), f"expected 3 matrices of {n} x {pitch.size}, got {data.shape}"
        )
    return PerformanceTables(tsr, pitch, data[:n], data[n : 2 * n], data[2 * n :])


class RotorTables:
    """Fast scalar bilinear look-up of Cp and Ct on a uniform TSR x pitch grid.

    Outside the grid the value at the nearest edge is used (clamped). Non-uniform grids are
    resampled onto a uniform one first.
    """

    def __init__(self, t: PerformanceTables):
        tsr, pitch, cp, ct = t.tsr, t.pitch, t.cp, t.ct
        if not (_uniform(tsr) and _uniform(pitch)):
            from scipy.interpolate import RegularGridInterpolator

            tsr_u = np.linspace(tsr[0], tsr[-1], 4 * tsr.size)
            pitch_u = np.linspace(pitch[0], pitch[-1], 4 * pitch.size)
            g = np.meshgrid(tsr_u, pitch_u, indexing="ij")
            pts = np.stack([g[0].ravel(), g[1].ravel()], axis=-1)
            cp = RegularGridInterpolator((tsr, pitch), cp)(pts).reshape(g[0].shape)
            ct = RegularGridInterpolator((tsr, pitch), ct)(pts).reshape(g[0].shape)
            tsr, pitch = tsr_u, pitch_u
        self.data = t
        self.tsr0, self.dtsr, self.ntsr = float(tsr[0]), float(tsr[1] - tsr[0]), tsr.size
        self.p0, self.dp, self.np_ = float(pitch[0]), float(pitch[1] - pitch[0]), pitch.size
        self._nx, self._ny = self.ntsr - 1, self.np_ - 1
        self._grid = (self.tsr0, self.dtsr, self.p0, self.dp, self._nx, self._ny)  # lookup's
        self._cp = [list(map(float, row)) for row in cp]
        self._ct = [list(map(float, row)) for row in ct]
        self.grid_tsr, self.grid_pitch = tsr, pitch
        self.cp_grid, self.ct_grid = np.asarray(cp), np.asarray(ct)

    @classmethod
    def from_file(cls, path: str | Path = DEFAULT_TABLES) -> RotorTables:
        return cls(read_tables(path))

    def lookup(self, tsr: float, pitch: float) -> tuple[float, float]:
        """(Cp, Ct) at tip-speed ratio ``tsr`` and pitch [rad]."""
        tsr0, dtsr, p0, dp, nx, ny = self._grid
        x = (tsr - tsr0) / dtsr
        y = (pitch - p0) / dp
        if x < 0.0:
            x = 0.0
        elif x > nx:
            x = float(nx)
        if y < 0.0:
            y = 0.0
        elif y > ny:
            y = float(ny)
        i = int(x)
        if i >= nx:
            i = nx - 1
        j = int(y)
        if j >= ny:
            j = ny - 1
        fx, fy = x - i, y - j
        gx, gy = 1.0 - fx, 1.0 - fy  # (as 1 - fx, by the float operation)
        j1 = j + 1
        a, b = self._cp[i], self._cp[i + 1]
        cp = (a[j] * gy + a[j1] * fy) * gx + (b[j] * gy + b[j1] * fy) * fx
        a, b = self._ct[i], self._ct[i + 1]
        ct = (a[j] * gy + a[j1] * fy) * gx + (b[j] * gy + b[j1] * fy) * fx
        return cp, ct

    def lookup_many(self, tsr, pitch) -> tuple[np.ndarray, np.ndarray]:
        """(Cp, Ct) arrays at broadcast arrays of ``tsr`` and ``pitch`` [rad].

        The same arithmetic as :meth:`lookup`, element by element and in the same order, so the
        values are bit-identical to scalar look-ups; for the controller tuning's sweeps. Worked
        in chunks of small arrays (no large temporaries to allocate and page in).
        """
        x, y = np.broadcast_arrays(np.asarray(tsr, dtype=float), np.asarray(pitch, dtype=float))
        shape = x.shape
        x, y = x.ravel(), y.ravel()
        cp, ct = np.empty(x.size), np.empty(x.size)
        nx, ny = self.ntsr - 1, self.np_ - 1
        gcp, gct = self.cp_grid.ravel(), self.ct_grid.ravel()
        w = self.np_
        for k in range(0, x.size, _CHUNK):
            gx = (x[k : k + _CHUNK] - self.tsr0) / self.dtsr
            gy = (y[k : k + _CHUNK] - self.p0) / self.dp
            np.clip(gx, 0.0, float(nx), out=gx)
            np.clip(gy, 0.0, float(ny), out=gy)
            i = np.minimum(gx.astype(np.intp), nx - 1)
            j = np.minimum(gy.astype(np.intp), ny - 1)
            fx, fy = gx - i, gy - j
            ex, ey = 1 - fx, 1 - fy
            i00 = i * w + j
            i10 = i00 + w
            for g, out in ((gcp, cp), (gct, ct)):
                out[k : k + _CHUNK] = (g[i00] * ey + g[i00 + 1] * fy) * ex + (
                    g[i10] * ey + g[i10 + 1] * fy
                ) * fx
        return cp.reshape(shape), ct.reshape(shape)

    def cp_max(self) -> tuple[float, float, float]:
        """(Cp_max, TSR, pitch) at the grid's maximum."""
        i, j = np.unravel_index(np.argmax(self.cp_grid), self.cp_grid.shape)
        return float(self.cp_grid[i, j]), float(self.grid_tsr[i]), float(self.grid_pitch[j])


def _uniform(v: np.ndarray) -> bool:
    d = np.diff(v)
    return v.size >= 2 and bool(np.allclose(d, d[0], rtol=1e-6, atol=1e-9))


__all__ = ["PerformanceTables", "RotorTables", "read_tables", "write_tables", "DEFAULT_TABLES"]
