"""The mooring of the FMU in fast mode: its loads at a pose (the FMU's own table), MoorPy's linear
stiffness at the mean offset, and the table's linear damping.

The mean offset is found with the mooring FMU's table (the same loads the time domain sees); the
stiffness about it is MoorPy's own analytic coupled stiffness (``System.getCoupledStiffnessA``)
of the line system the table was made from (its ``line_system`` attributes), which is independent
of the table's interpolation.
"""

from __future__ import annotations

import dataclasses
import json
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hexsim_common.errors import HexsimInputError
from mooring_fmu.interp import table_interpolator
from mooring_fmu.lines import LineSystemSpec, MooringSystem
from mooring_fmu.table import DEFAULT_TABLE, load_table

Array = NDArray[np.float64]


@lru_cache(maxsize=8)
def _table(path: str):
    return load_table(Path(path))


@lru_cache(maxsize=8)
def _system(spec_json: str) -> MooringSystem:
    fields = {f.name for f in dataclasses.fields(LineSystemSpec)}
    d = json.loads(spec_json)
    kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items() if k in fields}
    return MooringSystem(LineSystemSpec(**kw))


class Mooring:
    """Loads, stiffness and damping of a mooring table file (default: the FMU's shipped one)."""

    def __init__(self, table_file: str | Path | None = None, damping: Array | None = None):
        path = Path(table_file) if table_file else DEFAULT_TABLE
        if not path.is_file():
            raise HexsimInputError("mooring.table_file", f"not found: {path}")
        self.table = _table(str(path))
        self.interp = table_interpolator(self.table)
        d = np.zeros((6, 6)) if damping is None else np.asarray(damping, dtype=float)
        if self.table.damping is not None:
            d = d + self.table.damping
        self.damping = d

    def loads(self, pose: Array) -> Array:
        """(6,) mooring loads on the platform at ``pose`` (global, about the reference point)."""
        return self.interp(list(map(float, pose)))[0][:6]

    def stiffness(self, pose: Array) -> Array:
        """6x6 K = -dF/dpose at ``pose``: MoorPy's analytic stiffness of the line system."""
        spec = getattr(self.table, "line_system", None)
        if not spec:
            return self._table_stiffness(pose)
        ms = _system(json.dumps(spec, sort_keys=True))
        ms.solve(np.asarray(pose, dtype=float))
        return np.asarray(ms.system.getCoupledStiffnessA(lines_only=True), dtype=float)

    def mean_loads(self, pose: Array, sigma: Array, n: int = 5) -> Array:
        """(6,) mean load over independent Gaussian motions of std ``sigma`` about ``pose``:
        F(p) + sum_i (E F(p + sigma_i x e_i) - F(p)) (Gauss-Hermite, each coordinate alone: the
        diagonal second-order terms, the catenary's hardening in surge first)."""
        x, w = np.polynomial.hermite_e.hermegauss(n)
        w = w / w.sum()
        f0 = self.loads(pose)
        out = f0.copy()
        for i in range(6):
            if sigma[i] <= 0:
                continue
            e = np.zeros(6)
            e[i] = sigma[i]
            out += sum(wk * self.loads(pose + xk * e) for xk, wk in zip(x, w, strict=True)) - f0
        return out

    def stiffness_correction(self, pose: Array, sigma: Array, n: int = 5) -> Array:
        """E K(p + motion) - K(p) of the table's stiffness, as :meth:`mean_loads` (6x6)."""
        x, w = np.polynomial.hermite_e.hermegauss(n)
        w = w / w.sum()
        k0 = self._table_stiffness(pose)
        out = np.zeros((6, 6))
        for i in range(6):
            if sigma[i] <= 0:
                continue
            e = np.zeros(6)
            e[i] = sigma[i]
            out += sum(wk * self._table_stiffness(pose + xk * e)
                       for xk, wk in zip(x, w, strict=True)) - k0  # fmt: skip
        return out

    def _table_stiffness(self, pose: Array, dx: float = 0.1, dth: float = 1e-3) -> Array:
        """Central differences of the table (a table without its line system)."""
        K = np.zeros((6, 6))
        for j in range(6):
            e = np.zeros(6)
            e[j] = dx if j < 3 else dth
            K[:, j] = -(self.loads(pose + e) - self.loads(pose - e)) / (2 * e[j])
        return K
