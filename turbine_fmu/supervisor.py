"""Supervisory control: cut-in and cut-out, over-speed trip, shutdowns, parking and start-up.

States (the turbine FMU's ``turbine_state`` output, a Real with these codes):

- 0 parked: blades feathered (90 deg), generator off, rotor brake on;
- 1 producing: the operating controller (built-in or DISCON) runs;
- 2 starting: brake off, pitch from feather to the operating pitch at the normal rate, generator
  off; producing once the pitch is there and the rotor is within 5 % of its operating speed;
- 3 shutting down (normal stop): pitch to feather at ``shutdown_pitch_rate``, generator torque
  on the below-rated law (it brakes the rotor, and is zero below the cut-in generator speed), the
  brake on once the blades are feathered (-> parked; -> idling after a low-wind stop);
- 4 idling: blades feathered, generator off, brake off (the rotor turns freely, slowly);
- 5 tripped (emergency stop): pitch to feather at ``emergency_pitch_rate``, generator torque to
  zero, brake on at once; the turbine stays tripped.

Transitions (wind = the free wind at the hub, as a nacelle anemometer sees it; means over moving
windows of 1-s samples, filled with the initial wind at the start):

- producing -> shutting down: 600-s mean above ``cut_out_wind`` (25 m/s), 30-s mean above
  ``gust_limit`` (28 m/s), or ``shutdown_time`` reached; -> idling-bound stop: 600-s mean below
  ``cut_in_wind`` - 0.5 m/s;
- producing / starting -> tripped: rotor speed above ``overspeed_limit``;
- parked / idling -> starting: 600-s mean below ``restart_wind`` (20 m/s, the hysteresis of the
  cut-out) and 30-s mean within [``cut_in_wind``, ``cut_out_wind``], unless the stop was asked
  for (``shutdown_time``) or the turbine tripped.

At t = 0 the turbine is parked if ``start_parked`` or the initial wind is above the cut-out,
idling if the wind is below the cut-in, producing otherwise. Brake: Jonkman et al. 2009's
high-speed-shaft brake, 28 116.2 N m (x gearbox ratio on the rotor). Every transition is kept
with its reason in :attr:`Supervisor.events` (the FMU logs them). With a DISCON controller the
supervisor acts the same; after a restart the DISCON library resumes from its own internal
state (only the built-in controller is re-initialised at the start-up).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

PARKED, PRODUCING, STARTING, SHUTTING_DOWN, IDLING, TRIPPED = 0, 1, 2, 3, 4, 5
STATE_NAMES = {
    PARKED: "parked",
    PRODUCING: "producing",
    STARTING: "starting",
    SHUTTING_DOWN: "shutting down",
    IDLING: "idling",
    TRIPPED: "tripped",
}
FEATHER = math.radians(90.0)


@dataclass
class SupervisorParams:
    """Limits and rates of the supervisory control (see the module docstring)."""

    cut_in_wind: float = 3.0  # m/s
    cut_out_wind: float = 25.0  # m/s, 600-s mean
    restart_wind: float = 20.0  # m/s, 600-s mean to restart after a cut-out
    gust_limit: float = 28.0  # m/s, 30-s mean
    overspeed_limit: float = 1.25 * 12.1 * math.pi / 30  # rad/s, rotor
    shutdown_pitch_rate: float = math.radians(4.0)  # rad/s
    emergency_pitch_rate: float = math.radians(8.0)  # rad/s
    brake_torque: float = 97.0 * 28116.2  # N m on the rotor (HSS brake x gearbox ratio)
    start_parked: bool = False
    shutdown_time: float = -1.0  # s, negative: none


class MovingMean:
    """Mean over the last ``window`` seconds of 1-s block averages (the current block included
    once complete)."""

    def __init__(self, window: float, value: float):
        self.n = max(1, int(round(window)))
        self.blocks = deque([value] * self.n, maxlen=self.n)
        self.total = value * self.n
        self._acc = 0.0
        self._t = 0.0

    def add(self, value: float, dt: float) -> None:
        self._acc += value * dt
        self._t += dt
        if self._t >= 1.0 - 1e-9:
            block = self._acc / self._t
            self.total += block - self.blocks[0]
            self.blocks.append(block)
            self._acc = self._t = 0.0

    @property
    def mean(self) -> float:
        return self.total / self.n


class Supervisor:
    """State machine above the operating controller; one call per controller step."""

    def __init__(self, p: SupervisorParams, wind0: float):
        self.p = p
        self.mean600 = MovingMean(600.0, wind0)
        self.mean30 = MovingMean(30.0, wind0)
        self.events: list[tuple[float, int, str]] = []
        self.requested = False  # a stop asked for by shutdown_time: no restart
        self.target = FEATHER  # pitch target while starting
        if p.start_parked:
            self.state = PARKED
            self._event(0.0, PARKED, "start_parked set")
        elif wind0 > p.cut_out_wind:
            self.state = PARKED
            self._event(0.0, PARKED, f"initial wind {wind0:.1f} m/s > cut-out {p.cut_out_wind}")
        elif wind0 < p.cut_in_wind:
            self.state = IDLING
            self._event(0.0, IDLING, f"initial wind {wind0:.1f} m/s < cut-in {p.cut_in_wind}")
        else:
            self.state = PRODUCING
        self.after_stop = PARKED  # where a normal shutdown ends

    @property
    def operating(self) -> bool:
        return self.state == PRODUCING

    @property
    def braked(self) -> bool:
        return self.state in (PARKED, TRIPPED)

    def _event(self, t: float, state: int, reason: str) -> None:
        self.state = state
        self.events.append((t, state, reason))

    def update(self, t: float, dt: float, wind: float, rotor_speed: float) -> int:
        """Feed the anemometer and the rotor speed, apply the transitions; the new state."""
        p = self.p
        self.mean600.add(wind, dt)
        self.mean30.add(wind, dt)
        s = self.state
        if s in (PRODUCING, STARTING, SHUTTING_DOWN) and rotor_speed > p.overspeed_limit:
            self._event(t, TRIPPED, f"over-speed: rotor {rotor_speed:.3f} rad/s > "
                                    f"{p.overspeed_limit:.3f} rad/s, emergency stop")  # fmt: skip
            return self.state
        m600, m30 = self.mean600.mean, self.mean30.mean
        if s == PRODUCING:
            reason = None
            if 0.0 <= p.shutdown_time <= t:
                reason, self.requested = f"shutdown requested at t = {p.shutdown_time:g} s", True
            elif m600 > p.cut_out_wind:
                reason = f"cut-out: 600-s mean wind {m600:.2f} m/s > {p.cut_out_wind} m/s"
            elif m30 > p.gust_limit:
                reason = f"gust limit: 30-s mean wind {m30:.2f} m/s > {p.gust_limit} m/s"
            elif m600 < p.cut_in_wind - 0.5:
                reason = f"low wind: 600-s mean {m600:.2f} m/s < {p.cut_in_wind - 0.5} m/s"
                self.after_stop = IDLING
            if reason:
                if self.after_stop != IDLING:
                    self.after_stop = PARKED
                self._event(t, SHUTTING_DOWN, reason + ", normal shutdown")
        elif s in (PARKED, IDLING) and not self.requested:
            if m600 < p.restart_wind and p.cut_in_wind <= m30 <= p.cut_out_wind:
                self._event(t, STARTING, f"restart: 600-s mean {m600:.2f} m/s, 30-s mean "
                                         f"{m30:.2f} m/s")  # fmt: skip
        return self.state

    def command(
        self, dt: float, pitch: float, torque: float, gen_speed: float, law_torque: float,
        max_torque_rate: float,
    ) -> tuple[float, float]:
        """(generator torque, pitch) outside production; ``law_torque`` is the below-rated
        torque law at ``gen_speed``."""  # fmt: skip
        s = self.state
        if s == STARTING:
            rate, target = self.p.shutdown_pitch_rate, self.target
        elif s == TRIPPED:
            rate, target = self.p.emergency_pitch_rate, FEATHER
        else:
            rate, target = self.p.shutdown_pitch_rate, FEATHER
        d = rate * dt
        new_pitch = target if abs(target - pitch) <= d else pitch + math.copysign(d, target - pitch)
        if s == SHUTTING_DOWN:
            tq = min(law_torque, torque + max_torque_rate * dt)
            tq = max(tq, torque - max_torque_rate * dt, 0.0)
        elif s == TRIPPED:
            tq = 0.0  # generator disconnected
        else:
            tq = max(0.0, torque - max_torque_rate * dt)
        return tq, new_pitch

    def after_command(self, t: float, pitch: float) -> None:
        """End a normal shutdown once feathered."""
        if self.state == SHUTTING_DOWN and pitch >= FEATHER - 1e-9:
            end = self.after_stop
            self._event(t, end, "blades feathered" + (", brake on" if end == PARKED else ""))

    def get_state(self) -> dict:
        return {
            "state": self.state, "requested": self.requested, "after_stop": self.after_stop,
            "target": self.target, "m600": (list(self.mean600.blocks), self.mean600.total,
            self.mean600._acc, self.mean600._t), "m30": (list(self.mean30.blocks),
            self.mean30.total, self.mean30._acc, self.mean30._t), "n_events": len(self.events),
        }  # fmt: skip

    def set_state(self, st: dict) -> None:
        self.state, self.requested = st["state"], st["requested"]
        self.after_stop, self.target = st["after_stop"], st["target"]
        for mm, key in ((self.mean600, "m600"), (self.mean30, "m30")):
            blocks, mm.total, mm._acc, mm._t = st[key]
            mm.blocks = deque(blocks, maxlen=mm.n)
        del self.events[st["n_events"]:]
