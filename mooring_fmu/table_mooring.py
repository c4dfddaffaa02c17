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

from pathlib import Path

from pythonfmu.enums import Fmi2Status

from hexsim_common.errors import HexsimInputError
from hexsim_common.fmi_slave import HexsimSlave
from hexsim_common.signals import names
from mooring_fmu.interface import INPUTS, OUTPUTS, declare_mooring_io
from mooring_fmu.parameters import DAMPING_NAMES, OUT_OF_TABLE, TableParameters
from mooring_fmu.table import shipped_table
from mooring_fmu.table_model import TableMooring


class HexsimMooring(HexsimSlave):
    description = "Quasi-static catenary mooring (MoorPy look-up table), hexsim"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters(TableParameters)
        declare_mooring_io(self)
        self.declare_signals((OUT_OF_TABLE,), "output")
        self.model: TableMooring | None = None
        self._in = self.real_block(names(INPUTS))  # a view of the value store (no copy)
        self._write = self.real_writer(names(OUTPUTS) + (OUT_OF_TABLE.name,))

    def _table_path(self) -> Path:
        if self.table_file:
            return Path(self.table_file)
        return shipped_table(self.resources)

    def initialize(self) -> None:
        p = self.read_parameters(TableParameters)
        self.model = TableMooring.from_file(
            self._table_path(),
            damping=p.damping,
            damping_names=DAMPING_NAMES,
            warn=lambda msg: self.log(msg, Fmi2Status.warning),
        )
        self._write(self.model.loads(self._in.tolist()))

    def step(self, t: float, dt: float) -> None:
        if self.model is None:
            raise HexsimInputError("table_file", "no table loaded")
        self._write(self.model.loads(self._in.tolist()))

    def get_state(self):
        return self.model.get_state() if self.model else {"warned": False}

    def set_state(self, state):
        if self.model is not None:
            self.model.set_state(state)
