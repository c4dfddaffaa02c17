"""Mooring FMU slave class: quasi-static catenary loads from a line or 6-D pose look-up table.

Inputs: pose ``x y z roll pitch yaw`` and velocity ``vx vy vz wx wy wz`` of the platform reference
point (global frame). Outputs: ``Fx Fy Fz Mx My Mz`` on the platform, global frame, about the
reference point at its current position; ``tension1..3`` at the fairleads; ``out_of_table`` = 1 when
the pose was outside the table in this step (a pose table clamps each coordinate to its edge, a
line table each fairlead's span and height; one warning is logged per run). Parameter
``table_file``: a hexsim HDF5 or WEC-Sim/MOST ``.mat`` table, empty for the shipped default.
Optional linear damping F -= C (vx … wz) with C the table's ``/damping`` matrix plus the diagonal
parameters ``damping_x … damping_yaw``.
"""

import math
from pathlib import Path

import numpy as np
from pythonfmu.enums import Fmi2Status

from hexsim_common.errors import HexsimInputError, check_finite, check_positive
from hexsim_common.fmi_slave import HexsimSlave
from mooring_fmu.interface import LOADS, POSE, VEL, declare_mooring_io
from mooring_fmu.interp import table_interpolator
from mooring_fmu.table import load_table, shipped_table

DAMP = ("damping_x", "damping_y", "damping_z", "damping_roll", "damping_pitch", "damping_yaw")


class HexsimMooring(HexsimSlave):
    description = "Quasi-static catenary mooring (MoorPy look-up table), hexsim"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare(
            "table_file", "parameter", "", description="mooring table (.h5/.mat); empty = default",
            kind="string",
        )  # fmt: skip
        for name, unit in zip(DAMP, ("N.s/m",) * 3 + ("N.m.s/rad",) * 3, strict=True):
            self.declare(name, "parameter", 0.0, unit, f"linear damping, diagonal term {name[8:]}")
        declare_mooring_io(self)
        self.declare(
            "out_of_table", "output", 0.0, "",
            "1 if the pose was outside the table in this step (clamped), else 0 (Real, so the "
            "master records it)",
        )  # fmt: skip
        self._interp = None
        self._in = self.real_block((*POSE, *VEL))  # views of the value store (no copies)
        self._out = self.real_block((*LOADS, "tension1", "tension2", "tension3", "out_of_table"))
        self._damping = np.zeros((6, 6))
        self._damped = False
        self._warned = False

    def _table_path(self) -> Path:
        if self.table_file:
            return Path(self.table_file)
        return shipped_table(self.resources)

    def initialize(self) -> None:
        damp = np.diag([check_positive(n, getattr(self, n), allow_zero=True) for n in DAMP])
        table = load_table(self._table_path())
        self._interp = table_interpolator(table)
        self._damping = damp + (table.damping if table.damping is not None else 0.0)
        self._damped = bool(np.any(self._damping))
        self._update()

    def _update(self) -> None:
        vals = self._in
        if not math.isfinite(np.add.reduce(vals)):  # name the culprit
            for n, v in zip(POSE + VEL, vals.tolist(), strict=True):
                check_finite(n, v)
        pose = vals[:6].tolist()
        values, clamped = self._interp(pose)
        out = self._out
        n = min(len(values), 9)
        out[:n] = values[:n]
        out[n:9] = 0.0
        if self._damped:
            out[:6] -= self._damping @ vals[6:]
        out[9] = 1.0 if clamped else 0.0
        if clamped and not self._warned:
            self._warned = True
            self.log(
                f"pose {pose} is outside the mooring table ({self._interp.range_text()}): "
                "clamped to the table edge; out_of_table = 1 while it lasts (this warning is "
                "given once)",
                Fmi2Status.warning,
            )

    def step(self, t: float, dt: float) -> None:
        if self._interp is None:
            raise HexsimInputError("table_file", "no table loaded")
        self._update()

    def get_state(self):
        return {"warned": self._warned}

    def set_state(self, state):
        self._warned = bool(state["warned"])
