"""The turbine linearised at its steady operating point, with the closed-loop controller.

The same definitions as the turbine FMU: the aero tables (Cp, Ct), ``TurbineSpec`` and the
built-in controller's tuning (operating schedule, gain schedule), with the FMU's declared
parameter defaults (``turbine_fmu.turbine_slave``) and the scenario's overrides. Small signals
about the steady point at the mean wind U (time dependence exp(-i w t), d/dt -> s = -i w):

    J s dOmega = Q_v dv + Q_O dOmega + Q_b dbeta - Ng dTg            (rigid drivetrain)
    s dwf = c_lpf (Ng dOmega - dwf)                                  (generator-speed filter)
    region 3: dTg = -(Tg / wg) dwf (constant power); s di = ki dwf; dbeta = kp dwf + di + kf dqf
    region 2: dTg = 2 k wg dwf (k omega^2), dbeta = 0 (pitch held at fine pitch)
    s dqf = c_fl (dv_fa - dqf)                                       (floating feedback filter)
    dT = T_v dv + T_O dOmega + T_b dbeta,  dv = du_eff - dv_fa + U dn_x

with dv the rotor-normal apparent wind, du_eff the rotor-effective wind fluctuation and dv_fa the
hub's fore-aft velocity along the shaft (platform motion). Neglected (stated): the set-point
smoothing between the loops, saturations and rate limits, the gain-schedule slope, the torque PI
of region 2.5, the pitch-rate limit; the discrete filters are their continuous equivalents.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from hexsim_common.errors import HexsimInputError
from turbine_fmu.controller import BuiltinController, ControllerParams
from turbine_fmu.spec import TurbineSpec
from turbine_fmu.tables import DEFAULT_TABLES, RotorTables

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

# turbine FMU parameter -> TurbineSpec field (the FMU's own mapping)
SPEC_NAMES = {
    "tower_base_diameter": "tower_base_diameter",
    "tower_base_thickness": "tower_base_thickness",
    "tower_top_diameter": "tower_top_diameter",
    "tower_top_thickness": "tower_top_thickness",
    "tower_base_height": "tower_base",
    "tower_top_height": "tower_top",
    "tower_mass": "tower_mass",
    "tower_cog": "tower_cog",
    "rna_mass": "rna_mass",
    "rna_cog": "rna_cog",
}


def declared_defaults() -> dict[str, float]:
    """The turbine FMU's declared parameter defaults (tuning and tower), by FMU name."""
    from turbine_fmu import turbine_slave

    return {n: v for n, v, _, _ in (*turbine_slave._TUNING, *turbine_slave._TOWER)}


def turbine_setup(params: dict) -> tuple[RotorTables, TurbineSpec, ControllerParams]:
    """(tables, spec, controller parameters) of the turbine FMU for its start values ``params``."""
    if int(params.get("controller_kind", 0)) != 0:
        raise HexsimInputError("turbine.controller_kind", "fast mode models the built-in only")
    values = {**declared_defaults(), **params}
    spec = TurbineSpec(**{f: float(values[n]) for n, f in SPEC_NAMES.items()})
    fields = {f.name for f in dataclasses.fields(ControllerParams)}
    cp = ControllerParams(**{k: float(v) for k, v in values.items() if k in fields})
    cp.ps_percent = min(cp.ps_percent, 1.0)
    table = params.get("table_file") or DEFAULT_TABLES
    return _tables(str(table)), spec, cp


@lru_cache(maxsize=4)
def _tables(path: str) -> RotorTables:
    return RotorTables.from_file(path)


@dataclass
class OperatingPoint:
    """Steady operation at the mean wind and the sensitivities of thrust and torque."""

    wind: float  # m/s, rotor-normal
    rotor_speed: float  # rad/s
    pitch: float  # rad
    gen_torque: float  # N m (HSS)
    thrust: float  # N
    power: float  # W electrical
    region: int  # 2 (fine pitch, k omega^2) or 3 (pitch control, constant power)
    dT: Array  # (3,) dT/d(v, Omega, beta)
    dQ: Array  # (3,) dQaero/d(v, Omega, beta)
    kp: float  # pitch PI at the operating pitch
    ki: float


def _aero(tab: RotorTables, spec: TurbineSpec, v: float, om: float, beta: float):
    """(thrust, aero torque) of the tables at (v, Omega, beta)."""
    ra = 0.5 * spec.rho_air * math.pi * spec.rotor_radius**2
    cp, ct = tab.lookup(om * spec.rotor_radius / v, beta)
    return ra * v * v * ct, ra * v**3 * cp / om


def operating_point(
    tab: RotorTables, spec: TurbineSpec, ctl: BuiltinController, wind: float
) -> OperatingPoint:
    """The steady point at ``wind`` [m/s] from the controller's schedule; central differences of
    the tables over one grid cell for the sensitivities (the tables are bilinear)."""
    if not wind > 3.0:
        raise HexsimInputError("wind.speed", f"fast-mode turbine needs > 3 m/s, got {wind}")
    params = ctl.p
    om, beta = ctl.steady_guess(wind)
    T, Q = _aero(tab, spec, wind, om, beta)
    ng, eta = spec.gearbox_ratio, spec.generator_efficiency
    region = 3 if beta > params.min_pitch + 1e-6 else 2
    tg = Q / ng  # steady: Ng Tg = Q_aero
    hv = 0.5 * tab.dtsr * wind**2 / (om * spec.rotor_radius)  # one grid cell in TSR
    ho = 0.5 * tab.dtsr * wind / spec.rotor_radius
    hb = 0.5 * tab.dp
    dT, dQ = np.zeros(3), np.zeros(3)
    for k, (x, h) in enumerate(((wind, hv), (om, ho), (beta, hb))):
        args_p, args_m = [wind, om, beta], [wind, om, beta]
        args_p[k], args_m[k] = x + h, x - h
        (tp, qp), (tm, qm) = _aero(tab, spec, *args_p), _aero(tab, spec, *args_m)
        dT[k], dQ[k] = (tp - tm) / (2 * h), (qp - qm) / (2 * h)
    kp = float(np.interp(beta, ctl.tuning.pitch_sched, ctl.tuning.kp_sched))
    ki = float(np.interp(beta, ctl.tuning.pitch_sched, ctl.tuning.ki_sched))
    return OperatingPoint(wind, om, beta, tg, T, eta * tg * om * ng, region, dT, dQ, kp, ki)


@dataclass
class RotorResponse:
    """Closed-loop transfer functions per frequency to the apparent-wind input dv (and to the hub
    fore-aft velocity through the floating feedback): (nw,) complex each."""

    thrust_v: CArray  # dT / dv
    thrust_fa: CArray  # dT / dv_fa beyond -dT/dv (floating feedback path)
    shaft_v: CArray  # d(Ng Tg) / dv
    shaft_fa: CArray
    power_v: CArray  # dP_elec / dv
    power_fa: CArray
    pitch_v: CArray
    pitch_fa: CArray


def rotor_response(
    op: OperatingPoint, spec: TurbineSpec, params: ControllerParams, omega: Array
) -> RotorResponse:
    """Solve the linear drivetrain + controller per frequency for unit dv and unit dv_fa."""
    s = -1j * np.asarray(omega, dtype=float)
    ng, J = spec.gearbox_ratio, spec.drivetrain_inertia
    wg = op.rotor_speed * ng
    tv, to, tb = op.dT
    qv, qo, qb = op.dQ
    c_lpf, c_fl = params.lpf_corner, params.float_corner
    if op.region == 3:
        dtg_dwf = -op.gen_torque / wg
        kp, ki, kf = op.kp, op.ki, params.kp_float
    else:
        dtg_dwf = 2.0 * op.gen_torque / wg  # Tg = k wg^2
        kp = ki = kf = 0.0
    lpf = c_lpf / (s + c_lpf)  # dwf = lpf Ng dOmega
    flt = c_fl / (s + c_fl)  # dqf = flt dv_fa
    # dbeta = (kp + ki/s) dwf + kf dqf;  dTg = dtg_dwf dwf
    pid = kp + ki / s
    # J s dOm = qv dv + qo dOm + qb dbeta - ng dTg, with dwf = lpf ng dOm
    den = J * s - qo - (qb * pid - ng * dtg_dwf) * lpf * ng
    om_v = qv / den
    om_fa = qb * kf * flt / den
    out = {}
    for tag, om_, extra_b in (("v", om_v, 0.0), ("fa", om_fa, kf * flt)):
        wf = lpf * ng * om_
        beta = pid * wf + extra_b
        dtg = dtg_dwf * wf
        dv = 1.0 if tag == "v" else 0.0
        out[f"thrust_{tag}"] = tv * dv + to * om_ + tb * beta
        out[f"shaft_{tag}"] = ng * dtg
        out[f"power_{tag}"] = spec.generator_efficiency * (dtg * wg + op.gen_torque * ng * om_)
        out[f"pitch_{tag}"] = beta
    return RotorResponse(**out)


def steady_power_curve(tab: RotorTables, spec: TurbineSpec, ctl: BuiltinController, v: Array):
    """Steady electrical power [W] at winds ``v`` from the controller's schedule."""
    out = []
    for x in np.atleast_1d(v):
        if x <= 3.0:
            out.append(0.0)
            continue
        om, beta = ctl.steady_guess(float(x))
        _, q = _aero(tab, spec, float(x), om, beta)
        p = spec.generator_efficiency * q * om
        out.append(min(p, spec.rated_power))
    return np.asarray(out)


def gaussian_ensemble(
    tab: RotorTables,
    spec: TurbineSpec,
    ctl: BuiltinController,
    mean: float,
    sigma: float,
    n: int = 161,
) -> list[tuple[float, OperatingPoint]]:
    """Operating points on a uniform grid of winds over mean +- 4 sigma with the Gaussian's
    weights (statistical linearisation of the rotor and its controller: slopes, means and
    regions averaged over the wind's distribution instead of taken at the mean alone). A uniform
    grid, not Gauss-Hermite nodes: the closed-loop slopes jump at rated wind (region 2 to 3),
    which a few nodes sample badly."""
    if sigma <= 0:
        return [(1.0, operating_point(tab, spec, ctl, mean))]
    x = np.linspace(-4.0, 4.0, n)
    w = np.exp(-0.5 * x**2)
    w[[0, -1]] *= 0.5  # trapezoid
    out = []
    for xk, wk in zip(x, w, strict=True):
        v = mean + sigma * xk
        if v > 3.5:
            out.append((float(wk), operating_point(tab, spec, ctl, float(v))))
    tot = sum(wk for wk, _ in out)
    return [(wk / tot, op) for wk, op in out]


def ensemble_mean(ens: list[tuple[float, OperatingPoint]], wind: float) -> OperatingPoint:
    """The expected steady point (thrust, torque, power, speed, pitch) of an ensemble."""

    def avg(name):
        return float(sum(w * getattr(op, name) for w, op in ens))

    region = 3 if sum(w for w, op in ens if op.region == 3) >= 0.5 else 2
    return OperatingPoint(
        wind, avg("rotor_speed"), avg("pitch"), avg("gen_torque"), avg("thrust"), avg("power"),
        region, sum(w * op.dT for w, op in ens), sum(w * op.dQ for w, op in ens), avg("kp"),
        avg("ki"),
    )  # fmt: skip


def ensemble_response(
    ens: list[tuple[float, OperatingPoint]],
    spec: TurbineSpec,
    params: ControllerParams,
    omega: Array,
) -> RotorResponse:
    """The ensemble's weighted mean of the closed-loop transfer functions."""
    parts = [(w, rotor_response(op, spec, params, omega)) for w, op in ens]
    names = [f.name for f in dataclasses.fields(RotorResponse)]
    return RotorResponse(**{k: sum(w * getattr(r, k) for w, r in parts) for k in names})


def hermite_residuals(
    tab: RotorTables,
    spec: TurbineSpec,
    ctl: BuiltinController,
    mean: float,
    sigma: float,
    names: tuple[str, ...] = ("thrust", "power", "pitch"),
    n_max: int = 6,
    n_grid: int = 481,
) -> dict[str, Array]:
    """Variance of each order n = 2..n_max of the steady curves f(U + sigma x) in Hermite
    polynomials (Wiener-Hermite expansion of a Gaussian input): n! c_n^2 per order. What a
    linearisation loses: near rated the thrust curve is a hump, whose output variance is mostly
    second order in the wind (the quasi-steady part only; the order-1 part is the dynamic
    linear model's)."""
    from numpy.polynomial import hermite_e

    x = np.linspace(-6.0, 6.0, n_grid)
    pdf = np.exp(-0.5 * x**2) / math.sqrt(2 * math.pi)
    ops = [operating_point(tab, spec, ctl, float(v)) if v > 3.5 else None for v in mean + sigma * x]
    out = {}
    for name in names:
        f = np.array([getattr(op, name) if op is not None else 0.0 for op in ops])
        var = []
        for n in range(2, n_max + 1):
            he = hermite_e.hermeval(x, [0.0] * n + [1.0])
            c = np.trapezoid(f * he * pdf, x) / math.factorial(n)
            var.append(math.factorial(n) * c**2)
        out[name] = np.array(var)
    return out
