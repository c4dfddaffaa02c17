"""Mooring loads at one pose per call: lean 6-D multilinear interpolation of a pose table, and the
line-table evaluation (:class:`LineTableInterpolator`); :func:`table_interpolator` picks one.

scipy's RegularGridInterpolator costs ~100 µs per single-point call; here each call locates the
cell with ``bisect`` per axis (pure Python), builds the 64 corner weights with one gather and
one product over the axes, and contracts them with the cell's 64 rows of a contiguous (N, 9)
array (6 loads + 3 tensions). Outside the table each coordinate is clamped to the table's range
(documented behaviour: the load at the nearest table edge) and the call reports it.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence
from math import cos, sin, sqrt

import numpy as np
from numpy.typing import NDArray

from mooring_fmu.line_table import LineTable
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
        return self._at(pose)

    def values(self, pose: Sequence[float]) -> tuple[list[float], bool]:
        """:meth:`__call__` with the values as a list (what a slave publishes)."""
        v, clamped = self._at(pose)
        return v.tolist(), clamped

    def _at(self, pose: Sequence[float]) -> tuple[NDArray[np.float64], bool]:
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

    def range_text(self) -> str:
        """The table's bounds, for messages."""
        lo, hi = self.table.bounds()
        return f"bounds {lo.tolist()} .. {hi.tolist()}"


class LineTableInterpolator:
    """Loads and tensions at one pose from a :class:`~mooring_fmu.line_table.LineTable`.

    Pure-Python scalar arithmetic (cheaper than numpy calls for 3 lines): R = Rz Ry Rx, each
    fairlead's arm r = R f and position p = pose + r, its span and height from the anchor,
    bilinear interpolation of the pulls (hf towards the anchor, vf down; the 4 + 4 corner values
    of each cell kept together in one tuple), the pull vector F, and the sums of F and r x F. A
    fairlead outside the table's (span, height) range is clamped to its edge (the call reports
    it).
    """

    def __init__(self, table: LineTable):
        self.table = table
        self._s0, self._h0 = float(table.span[0]), float(table.height[0])
        self._inv_ds = 1.0 / float(table.span[1] - table.span[0])
        self._inv_dh = 1.0 / float(table.height[1] - table.height[0])
        self._ns, self._nh = table.hf.shape
        ns, nh = self._ns, self._nh
        h, v = table.hf.tolist(), table.vf.tolist()
        # cell k = i nh + j (None for j = nh - 1): hf, vf at (i, j), (i, j+1), (i+1, j), (i+1, j+1)
        self._cells = [
            (h[i][j], h[i][j + 1], h[i + 1][j], h[i + 1][j + 1],
             v[i][j], v[i][j + 1], v[i + 1][j], v[i + 1][j + 1]) if j < nh - 1 else None
            for i in range(ns - 1) for j in range(nh)
        ]  # fmt: skip
        self._lines = [(*f, *a) for f, a in zip(table.fairleads.tolist(), table.anchors.tolist(),
                                                strict=True)]  # fmt: skip

    def range_text(self) -> str:
        """The table's range, for messages."""
        t = self.table
        return (f"line table: span {t.span[0]:.2f} .. {t.span[-1]:.2f} m, height above the "
                f"anchor {t.height[0]:.2f} .. {t.height[-1]:.2f} m")  # fmt: skip

    def __call__(self, pose: Sequence[float]) -> tuple[NDArray[np.float64], bool]:
        """(values, clamped): values = (Fx Fy Fz Mx My Mz, tension1..n) at ``pose``."""
        values, clamped = self.values(pose)
        return np.array(values), clamped

    def values(self, pose: Sequence[float]) -> tuple[list[float], bool]:
        """:meth:`__call__` with the values as a list (what a slave publishes)."""
        x, y, z, roll, pitch, yaw = pose
        cr, sr, cp, sp, cy, sy = cos(roll), sin(roll), cos(pitch), sin(pitch), cos(yaw), sin(yaw)
        r00, r01, r02 = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
        r10, r11, r12 = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
        r20, r21, r22 = -sp, cp * sr, cp * cr
        s0, h0, inv_ds, inv_dh = self._s0, self._h0, self._inv_ds, self._inv_dh
        ns, nh, cells = self._ns, self._nh, self._cells
        i_end, j_end = ns - 1, nh - 1
        fx = fy = fz = mx = my = mz = 0.0
        clamped = False
        tensions = []
        for lx, ly, lz, ax, ay, az in self._lines:
            rx = r00 * lx + r01 * ly + r02 * lz
            ry = r10 * lx + r11 * ly + r12 * lz
            rz = r20 * lx + r21 * ly + r22 * lz
            dx = ax - x - rx
            dy = ay - y - ry
            span = sqrt(dx * dx + dy * dy)
            u = (span - s0) * inv_ds
            v = (z + rz - az - h0) * inv_dh
            i = int(u)
            j = int(v)
            if u < 0.0 or v < 0.0 or i >= i_end or j >= j_end:
                clamped = True
                u = min(max(u, 0.0), ns - 1.0)
                v = min(max(v, 0.0), nh - 1.0)
                i = min(int(u), ns - 2)
                j = min(int(v), nh - 2)
            u -= i
            v -= j
            h00, h01, h10, h11, v00, v01, v10, v11 = cells[i * nh + j]
            a, b, c, d = (1.0 - u) * (1.0 - v), (1.0 - u) * v, u * (1.0 - v), u * v
            hf = a * h00 + b * h01 + c * h10 + d * h11
            vf = a * v00 + b * v01 + c * v10 + d * v11
            gx = hf * dx / span
            gy = hf * dy / span
            fx += gx
            fy += gy
            fz -= vf
            mx -= ry * vf + rz * gy
            my += rz * gx + rx * vf
            mz += rx * gy - ry * gx
            tensions.append(sqrt(hf * hf + vf * vf))
        return [fx, fy, fz, mx, my, mz, *tensions], clamped


def table_interpolator(
    table: MooringTable | LineTable,
) -> TableInterpolator | LineTableInterpolator:
    """The interpolator of a 6-D pose table (multilinear) or of a line table."""
    if isinstance(table, LineTable):
        return LineTableInterpolator(table)
    return TableInterpolator(table)
