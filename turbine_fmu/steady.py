"""Steady operation by time simulation: run the turbine in constant wind and average the end."""

from __future__ import annotations

import math
from dataclasses import dataclass

from turbine_fmu.controller import ControllerParams
from turbine_fmu.spec import TurbineSpec
from turbine_fmu.tables import RotorTables
from turbine_fmu.turbine import Turbine, WindSetup


@dataclass
class SteadyPoint:
    wind: float  # m/s
    rotor_speed: float  # rad/s
    pitch: float  # rad
    gen_torque: float  # N m
    power_elec: float  # W
    thrust: float  # N, aerodynamic
    cp: float
    ct: float


def steady_point(
    tables: RotorTables,
    wind: float,
    duration: float = 150.0,
    average: float = 20.0,
    dt: float = 0.02,
    spec: TurbineSpec | None = None,
    params: ControllerParams | None = None,
) -> SteadyPoint:
    """Simulate ``duration`` seconds at constant ``wind`` and average the last ``average`` s."""
    tb = Turbine(tables, spec, WindSetup(kind=0, speed=wind), params)
    n = int(round(duration / dt))
    m = int(round(average / dt))
    acc = [0.0] * 8
    for i in range(n):
        tb.step(dt)
        if i >= n - m:
            for k, v in enumerate(
                (tb.rotor_speed, tb.pitch, tb.gen_torque, tb.power_elec, tb.thrust, tb.cp, tb.ct)
            ):
                acc[k] += v / m
    return SteadyPoint(wind, *acc[:7])


def rpm(omega: float) -> float:
    return omega * 30 / math.pi
