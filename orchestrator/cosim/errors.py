"""How a co-simulation run ends early: an FMU's error, an FMU's own end, or divergence."""

from __future__ import annotations

_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]  # fmi2Status names


class FmuError(RuntimeError):
    """An FMU refused a call: names the FMU, the time, the FMI function and its log."""

    def __init__(self, component: str, time: float, function: str, status: int, messages):
        self.component = component
        self.time = time
        self.function = function
        self.status = status
        self.messages = list(messages)
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        said = "; ".join(m.strip() for m in self.messages) or "(nothing logged)"
        super().__init__(
            f"FMU '{component}' failed at t = {time:.6g} s: {function} returned {label}. "
            f"It logged: {said}"
        )

    def __reduce__(self):  # to travel from a worker process (orchestrator.cosim.worker)
        return (type(self), (self.component, self.time, self.function, self.status, self.messages))


class FmuEndedRun(Exception):
    """An FMU asked to end the simulation (fmi2Discard + fmi2Terminated): a normal end."""

    def __init__(self, component: str, time: float):
        self.component, self.time = component, time
        super().__init__(
            f"FMU '{component}' ended the run at t = {time:.6g} s "
            "(fmi2DoStep returned fmi2Discard with fmi2Terminated true)"
        )

    def __reduce__(self):
        return (FmuEndedRun, (self.component, self.time))


class DivergenceError(RuntimeError):
    """A recorded or connected value became NaN, infinite or larger than the limit."""

    def __init__(self, time: float, variable: str, value: float, limit: float):
        self.time, self.variable, self.value = time, variable, value
        super().__init__(
            f"diverging state at t = {time:.6g} s: {variable} = {value:g} "
            f"(NaN, infinite or |value| >= {limit:g})"
        )
