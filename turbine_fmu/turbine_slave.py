"""Turbine FMU: thin pythonfmu wrapper over :class:`turbine_fmu.turbine.Turbine`.

Inputs, outputs and the fixed parameter names follow the interface contract; see the README
paragraph "turbine.fmu" for use on its own.
"""

from __future__ import annotations

from operator import attrgetter

from pythonfmu.enums import Fmi2Status

from hexsim_common.fmi_slave import HexsimSlave
from hexsim_common.signals import LOAD, inputs_of, names
from turbine_fmu.model import build_turbine
from turbine_fmu.parameters import (
    MODEL_ATTRIBUTES,
    OUTPUTS,
    TurbineParameters,
)
from turbine_fmu.supervisor import PRODUCING, STATE_NAMES
from turbine_fmu.turbine import Turbine

# every module is imported here, at load time (turbine_fmu.model imports the rest): pythonfmu
# FMUs of one process share sys.modules, and a later instance's import must not depend on the
# first instance's (maybe deleted) folder
INPUTS = inputs_of("turbine")


class HexsimTurbine(HexsimSlave):
    description = "NREL 5 MW turbine: BEMT tables, ROSCO-style or DISCON controller, wind, loads"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_parameters(TurbineParameters)
        self.declare_signals(INPUTS, "input")
        self.declare_signals(LOAD, "output")
        self.declare_signals(OUTPUTS, "output")
        self.model: Turbine | None = None
        self._in_names = names(INPUTS)
        self._in = self.real_block(self._in_names)  # views of the value store (no copies)
        self._write_out = self.real_writer(names(LOAD + OUTPUTS))
        self._values = attrgetter(*(MODEL_ATTRIBUTES[s.name] for s in OUTPUTS))  # by name

    # -- set-up ---------------------------------------------------------------------------------
    def initialize(self) -> None:
        self.model = build_turbine(self.read_parameters(TurbineParameters), self.resources)
        self._n_events = 0
        self.model.set_inputs(self._in.tolist())
        self.model.evaluate()
        self._publish()

    def _publish(self) -> None:
        m = self.model
        self._write_out(m.loads + self._values(m))  # two tuples
        if len(m.supervisor.events) != self._n_events:
            self._log_events()

    def _log_events(self) -> None:
        events = self.model.supervisor.events
        for t, state, reason in events[self._n_events :]:
            self.log(
                f"turbine_state {state} ({STATE_NAMES[state]}) at t = {t:.2f} s: {reason}",
                Fmi2Status.ok if state == PRODUCING else Fmi2Status.warning,
            )
        self._n_events = len(events)

    # -- stepping -------------------------------------------------------------------------------
    def step(self, t: float, dt: float) -> None:
        m = self.model
        m.set_inputs(self._in.tolist())
        m.step(dt)
        om = m.rotor_speed
        if not om <= 10.0:  # NaN or a runaway (the model keeps it >= 0)
            raise RuntimeError(f"rotor_speed runaway or non-finite: {om} rad/s")
        self._publish()

    def get_state(self):
        return self.model.get_state() if self.model else {}

    def set_state(self, state):
        if self.model and state:
            self.model.set_state(state)
            self._publish()
