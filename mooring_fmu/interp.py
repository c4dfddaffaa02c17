"""Lean 6-D multilinear interpolation of a mooring table, for one pose per call.

scipy's RegularGridInterpolator costs ~100 µs per single-point call; here each call locates the
cell with ``bisect`` per axis (pure Python), builds the 64 corner weights with one gather and
one product over the axes, and contracts them with the cell's 64 rows of a contiguous (N, 9)
array (6 loads + 3 tensions). Outside the table each coordinate is clamped to the table's range
(documented behaviour: the load at the nearest table edge) and the call reports it.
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
        # per axis, for one loop in __call__: breakpoints, ends, 1/spacing, last cell, stride
        self._axes = list(
            zip(self._bp, self._lo, self._hi, self._inv_h, self._last, strides, strict=True)
        )
        # corner c's factor on axis d is (1 - t_d, t_d)[bit]: index 2 d + bit of (1 - t_0, t_0,
        # 1 - t_1, ...); (6, 64), reduced over axis 0 in axis order (the same products as the
        # nested loops of the plain-Python form, to the bit)
        self._widx = np.ascontiguousarray((2 * np.arange(6)[:, None] + bits.T).astype(np.intp))

    def __call__(self, pose: Sequence[float]) -> tuple[NDArray[np.float64], bool]:
        """(values, clamped): values = (Fx Fy Fz Mx My Mz, tension1..n) at ``pose``."""
        base = 0
        clamped = False
        tw = []
        for x, (bp, lo, hi, inv_h, last, stride) in zip(pose, self._axes, strict=True):
            if x <= lo:
                if x < lo:
                    clamped = True
                x = lo
                i = 0
            elif x >= hi:
                if x > hi:
                    clamped = True
                x = hi
                i = last
            else:
                i = bisect_right(bp, x) - 1
            t = (x - bp[i]) * inv_h[i]
            tw.append(1.0 - t)
            tw.append(t)
            base += i * stride
        w = np.multiply.reduce(np.array(tw).take(self._widx), axis=0)  # corner weights (64,)
        rows = self._values.take(self._offsets + base, axis=0)
        return w @ rows, clamped
