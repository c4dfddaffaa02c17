"""Toy slave: the pattern every hexsim FMU follows (thin wrapper over plain physics)."""

from hexsim_common.errors import check_positive
from hexsim_common.fmi_slave import HexsimSlave
from toy_fmu.lag import lag_step


class HexsimToy(HexsimSlave):
    description = "first-order lag (builder test)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare("tau", "parameter", 2.0, "s", "time constant")
        self.declare("u", "input", 0.0, "m", "input")
        self.declare("x", "output", 0.0, "m", "state")

    def initialize(self):
        check_positive("tau", self.tau)

    def step(self, t, dt):
        self.x = lag_step(self.x, self.u, self.tau, dt)

    def get_state(self):
        return {"x": self.x}

    def set_state(self, state):
        self.x = state["x"]
