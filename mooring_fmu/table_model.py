"""Quasi-static mooring from a look-up table: the model the table mooring FMU steps.

:class:`TableMooring` gives the load on the platform (global frame, about the reference point at
its current position) and the fairlead tensions at a pose, interpolated in a 6-D pose table or a
line table (``mooring_fmu.interp``), clamped to the table's edges (warned once), minus an
optional linear damping C (vx ... wz): C the table's ``/damping`` matrix plus a diagonal.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexsim_common.errors import check_finite, check_positive
from hexsim_common.logs import get_logger
from hexsim_common.signals import POSE, VELOCITY, names
from mooring_fmu.interp import table_interpolator
from mooring_fmu.table import LineTable, MooringTable, load_table

log = get_logger("mooring.table")
N_OUT = 10  # Fx .. Mz, tension1 .. 3, out_of_table
_IN_NAMES = names(POSE) + names(VELOCITY)


class TableMooring:
    """Loads and tensions of a mooring table at a pose and velocity.

    ``damping``: the diagonal of an extra linear damping (surge .. yaw: N s/m, N m s/rad), >= 0.
    ``warn``: called once with a message the first time a pose leaves the table (default: the
    ``hexsim.mooring.table`` logger).
    """

    def __init__(
        self,
        table: MooringTable | LineTable,
        damping: Sequence[float] = (0.0,) * 6,
        warn: Callable[[str], None] | None = None,
        damping_names: Sequence[str] = ("damping",) * 6,
    ):
        diag = [check_positive(n, v, allow_zero=True) for n, v in zip(damping_names, damping,
                                                                       strict=True)]  # fmt: skip
        self._interp = table_interpolator(table)
        self.damping = np.diag(diag) + (table.damping if table.damping is not None else 0.0)
        self._damped = bool(np.any(self.damping))
        self._warn = warn or log.warning
        self.warned = False

    @classmethod
    def from_file(cls, path: str | Path, **kwargs) -> TableMooring:
        """The model of a table file (hexsim HDF5 or WEC-Sim/MOST ``.mat``)."""
        return cls(load_table(path), **kwargs)

    def step(self, pose: ArrayLike, velocity: ArrayLike, out: NDArray | None = None) -> NDArray:
        """``out`` (10 floats, made if None): Fx .. Mz, tension1 .. 3 (0 for lines the table
        lacks), and 1.0 if the pose was outside the table (clamped), else 0.0."""
        x = np.asarray(pose, dtype=float).tolist() + np.asarray(velocity, dtype=float).tolist()
        if out is None:
            out = np.empty(N_OUT)
        out[:] = self.loads(x)
        return out

    def loads(self, x: list[float]) -> list[float]:
        """:meth:`step` of ``x`` = pose + velocity (12 floats, a list) as a list of 10 floats."""
        if not math.isfinite(sum(x)):  # a finite sum: all finite; else name one
            for name, value in zip(_IN_NAMES, x, strict=True):
                check_finite(name, value)
        pose = x[:6]
        values, clamped = self._interp.values(pose)
        n = len(values)
        if n != 9:  # a table without (all) tensions, or with more lines
            values = values[:9] + [0.0] * (9 - n)
        if self._damped:
            values[:6] = (np.array(values[:6]) - self.damping @ np.array(x[6:])).tolist()
        values.append(1.0 if clamped else 0.0)
        if clamped and not self.warned:
            self.warned = True
            self._warn(
                f"pose {pose} is outside the mooring table ({self._interp.range_text()}): "
                "clamped to the table edge; out_of_table = 1 while it lasts (this warning is "
                "given once)"
            )
        return values

    def get_state(self) -> dict:
        return {"warned": self.warned}

    def set_state(self, state: dict) -> None:
        self.warned = bool(state["warned"])
