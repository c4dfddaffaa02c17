"""Lean 6-D multilinear interpolation of a mooring table, for one pose per call.

scipy's RegularGridInterpolator costs ~100 µs per single-point call; here each call locates the
cell with ``bisect`` per axis (pure Python), builds the 64 corner weights in plain Python
and contracts them with the cell's 64 rows of a contiguous (N, 9) array (6 loads + 3
tensions). Outside the table each coordinate is clamped to the table's range (documented
behaviour: the load at the nearest table edge) and the call reports it.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from mooring_fmu.table import MooringTable


class TableInterpolator:
    """Multilinear interpolation of loads and tensions with clamping at the table edges."""

    def __init__(self, table: MooringTable):
        self.table = table
        shape = table.shape
        ntens = 0 if table.tensions is None else table.tensions.shape[-1]
        cols = [table.loads.reshape(-1, 6)]
        if ntens:
            cols.append(table.tensions.reshape(-1, ntens))
        self.n_tensions = ntens
        self._values = np.ascontiguousarray(np.concatenate(cols, axis=1), dtype=float)
        strides = [int(np.prod(shape[d + 1 :])) for d in range(6)]
        self._strides = strides
        self._bp = [b.tolist() for b in table.breakpoints]
        self._lo = [b[0] for b in self._bp]
        self._hi = [b[-1] for b in self._bp]
        self._inv_h = [(1.0 / np.diff(b)).tolist() for b in table.breakpoints]
        self._last = [n - 2 for n in shape]
        bits = np.array([[(c >> (5 - d)) & 1 for d in range(6)] for c in range(64)])
        self._offsets = (bits * np.array(strides)).sum(axis=1)

    def __call__(self, pose: Sequence[float]) -> tuple[NDArray[np.float64], bool]:
        """(values, clamped): values = (Fx Fy Fz Mx My Mz, tension1..n) at ``pose``."""
        base = 0
        clamped = False
        t = [0.0] * 6
        for d in range(6):
            x = pose[d]
            if x <= self._lo[d]:
                if x < self._lo[d]:
                    clamped = True
                x = self._lo[d]
                i = 0
            elif x >= self._hi[d]:
                if x > self._hi[d]:
                    clamped = True
                x = self._hi[d]
                i = self._last[d]
            else:
                i = bisect_right(self._bp[d], x) - 1
            t[d] = (x - self._bp[d][i]) * self._inv_h[d][i]
            base += i * self._strides[d]
        w = [1.0]  # corner weights, first axis most significant (as in ``_offsets``)
        for x in t:
            u = 1.0 - x
            nxt = []
            for v in w:
                nxt.append(v * u)
                nxt.append(v * x)
            w = nxt
        rows = self._values.take(self._offsets + base, axis=0)
        return np.array(w) @ rows, clamped
