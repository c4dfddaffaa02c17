"""The hydro FMU: platform + three hinged flaps in waves (a thin wrapper of
hydro_fmu.timedomain.dynamics).

Inputs: the turbine's aerodynamic loads aero_F*/M* and the mooring loads moor_F*/M*, 6-vectors in
the global frame about the platform reference point. Outputs: pose, velocity (angular velocity
global), accelerations, flap angles/rates, PTO torques/absorbed powers, wave elevation at the
origin. The baseline hydro database ships in the FMU's resources (``baseline_hydro.h5``);
``database_file`` points to another one. ``pto_damping_i`` < 0 means "auto": the paper's
K_p,opt of flap i for ``wave_period`` (0 = no damping).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hexsim_common.errors import HexsimInputError, check_finite_named, check_positive
from hexsim_common.fmi_slave import HexsimSlave
from hexsim_common.signals import AERO_LOAD, MOOR_LOAD, names
from hydro_fmu.parameters import INPUTS, OUTPUT_GROUPS, OUTPUTS, HydroParameters


class HexsimHydro(HexsimSlave):
    description = (
        "Hybrid hexagonal platform with three hinged flap WECs: Cummins equation, waves, PTO"
    )

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        from hydro_fmu.timedomain.dynamics import HydroDynamics

        self.declare_parameters(HydroParameters)
        self.declare_signals(INPUTS, "input")
        self.declare_signals(OUTPUTS, "output")
        self._dyn = None
        self._inputs = names(INPUTS)
        self._in = self.real_block(self._inputs)  # views of the value store (no copies)
        self._aero = self.real_block(names(AERO_LOAD))
        self._moor = self.real_block(names(MOOR_LOAD))
        self._load = np.zeros(6)  # aero + moor
        # the outputs' block of the store, published from HydroDynamics.output_buffer with one
        # take: the buffer's index of each variable, group by group of OUTPUT_LAYOUT
        published = []
        for group, n in HydroDynamics.OUTPUT_LAYOUT:
            if len(OUTPUT_GROUPS[group]) != n:
                raise RuntimeError(f"output group {group!r}: {n} values, "
                                   f"{len(OUTPUT_GROUPS[group])} variables")  # fmt: skip
            published += names(OUTPUT_GROUPS[group])
        at = dict(zip(published, HydroDynamics.OUTPUT_INDEX, strict=True))
        outputs = names(OUTPUTS)
        if set(at) != set(outputs):
            raise RuntimeError("the output groups are not the outputs")
        self._out_block = self.real_block(outputs)
        self._out_index = np.array([at[n] for n in outputs], dtype=np.intp)

    # -- set-up ---------------------------------------------------------------------------------
    def _database_path(self) -> Path:
        if self.database_file:
            return Path(self.database_file)
        return Path(self.resources or ".") / "baseline_hydro.h5"

    def initialize(self) -> None:
        from hydro_fmu.timedomain.assemble import build_dynamics

        check_positive("internal_step", self.internal_step)
        path = self._database_path()
        if not path.is_file():
            raise HexsimInputError("database_file", f"hydro database not found: {path}")
        self._dyn = build_dynamics(
            path,
            self.read_parameters(HydroParameters),
            radiation_cache=Path(self.resources or ".") / "baseline_radiation.npz",
        )
        self.log(self._dyn.rad.report().splitlines()[0])
        self._publish()

    # -- stepping -------------------------------------------------------------------------------
    def step(self, t: float, dt: float) -> None:
        np.add(self._aero, self._moor, out=self._load)
        try:
            self._dyn.step(t, dt, self._load)
        except HexsimInputError:  # a non-finite load: name the input
            check_finite_named(self._inputs, self._in.tolist())
            raise
        self._dyn.output_buffer.take(self._out_index, out=self._out_block)

    def _publish(self) -> None:
        self._dyn.output_buffer.take(self._out_index, out=self._out_block)

    def get_state(self):
        return {} if self._dyn is None else self._dyn.get_state()

    def set_state(self, state):
        if state and self._dyn is not None:
            self._dyn.set_state(state)
            self._publish()
