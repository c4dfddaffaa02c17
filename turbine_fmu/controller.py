"""Built-in ROSCO-style controller: torque below rated, gain-scheduled PI collective pitch above.

Follows ROSCO (Abbas et al., Wind Energ. Sci. 7, 2022, and ROSCO's ``Controllers.f90``):

- generator-speed first-order low-pass filter;
- torque: the NREL 5 MW reference law below rated (Jonkman et al. 2009, sec. 7.2): region 1 no
  torque below the cut-in generator speed (670 rpm), region 1 1/2 a straight line from there to
  the region-2 curve at 871 rpm (the minimum rotor speed: 7.5 rpm at 5 m/s), region 2
  k*omega^2 for maximum Cp (k from the tables' Cp_max and its TSR); a PI loop on the generator
  speed for the region-2.5 transition (ROSCO ``VS_ControlMode = 1``), saturated between that law
  and constant power (``VS_ConstPower = 1``, region 3) / the maximum torque, rate limited;
- pitch: PI on the generator speed with gains scheduled on pitch, computed from the tables'
  sensitivities dtau/domega, dtau/dbeta at the above-rated operating points (ROSCO's tuning:
  Kp = -(2 zeta omega + A)/(B Ng), Ki = -omega^2/(B Ng), A = dtau/domega/J, B = dtau/dbeta/J);
- set-point smoothing between the two loops (ROSCO ``SS_Mode = 1``);
- minimum pitch from peak shaving on a wind-speed estimate (ROSCO ``PS_Mode = 1``; the estimate is
  the low-pass-filtered rotor-effective wind, as ROSCO's ``WE_Mode = 0``);
- floating feedback: pitch increment Kp_float x the low-pass-filtered fore-aft velocity of the
  hub along the shaft (the paper's K_v on MOST's tower-top velocity; ROSCO ``Fl_Mode = 1``;
  positive = moving downwind, which pitches to feather and lowers the thrust);
- pitch saturation and rate limit, torque saturation and rate limit.

The per-step work is plain-Python scalar arithmetic on precomputed uniform grids.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from turbine_fmu.spec import TurbineSpec
from turbine_fmu.tables import RotorTables

# The paper's turbine, by turbine FMU parameter name: its controller tuning (its sec. "wind
# turbine model": omega_g 0.12 rad/s, xi_g 1.5, omega_theta 0.33 rad/s, xi_theta 5.1, K_v 0.31),
# gains from the aerodynamic pole only, and no tower drag. With it the pitch loop's bandwidth sits
# on this platform's pitch mode (0.43 rad/s) and the floating turbine runs into a limit cycle
# above rated (issue 13); it is kept to reproduce the paper's figures.
PAPER_TUNING: dict[str, float] = {
    "omega_vs": 0.12,
    "zeta_vs": 1.5,
    "omega_pc": 0.33,
    "zeta_pc": 5.1,
    "kp_float": 0.31,
    "pc_const_power_pole": 0.0,
    "ps_percent": 1.0,
    "tower_drag_coefficient": 0.0,
}


@dataclass
class ControllerParams:
    """Tuning: the torque loop as the paper's, the pitch loop placed below the platform's pitch
    mode (ROSCO's floating rule), ROSCO NREL 5 MW DISCON.IN for the rest (``PAPER_TUNING``)."""

    omega_vs: float = 0.12  # rad/s, torque loop (paper)
    zeta_vs: float = 1.5
    omega_pc: float = 0.2  # rad/s, pitch loop, below the platform pitch mode (paper: 0.33)
    zeta_pc: float = 0.7  # (paper: 5.1)
    # rad/(m/s) = s/m, gain on the hub's fore-aft velocity (paper's K_v 0.31; ROSCO's Fl_Kp rule,
    # (dQ/dv)/(dQ/dbeta) at 1.05 x rated wind, gives 0.059 here; 0 = off, as ROSCO's NREL 5 MW)
    kp_float: float = 0.0
    float_corner: float = 1.0  # rad/s, low-pass on the hub fore-aft velocity
    lpf_corner: float = 1.5708  # rad/s, generator speed filter (F_LPFCornerFreq)
    ss_corner: float = 0.6283  # rad/s, set-point smoother filter (F_SSCornerFreq)
    ss_vs_gain: float = 1.0
    ss_pc_gain: float = 0.05
    we_corner: float = 0.20944  # rad/s, wind-speed estimate filter (F_WECornerFreq)
    # peak shaving: max thrust / unconstrained peak thrust (1 = off; the paper's and Jonkman's).
    # 0.85 keeps the blades off fine pitch near rated on the floating platform (at 12 m/s the
    # platform pitch std is 0.56 deg without, 0.14 deg with it) for 2 % of the power at 11-12 m/s
    ps_percent: float = 0.85
    min_pitch: float = 0.0  # fine pitch [rad]
    max_pitch: float = math.radians(90.0)
    max_pitch_rate: float = math.radians(8.0)  # rad/s (paper: 8 deg/s)
    max_torque: float = 47402.9  # N m, HSS (VS_MaxTq)
    max_torque_rate: float = 40000.0  # N m/s (VS_MaxRat)
    min_gen_speed: float = 34.64286  # rad/s (VS_MinOMSpd)
    # 1: the pitch-loop plant pole includes the constant-power torque's P / (J omega^2), as
    # ROSCO's tuning does with VS_ConstPower = 1; 0: the aerodynamic pole only (paper's tuning)
    pc_const_power_pole: float = 1.0

    @classmethod
    def paper(cls, **changes) -> ControllerParams:
        """The paper's tuning (the controller entries of ``PAPER_TUNING``), with ``changes``."""
        names = {f.name for f in fields(cls)}
        return cls(**{**{k: v for k, v in PAPER_TUNING.items() if k in names}, **changes})
    cut_in_gen_speed: float = 670.0 * math.pi / 30  # rad/s, region 1 -> 1 1/2 (VS_CtInSp)
    region2_gen_speed: float = 871.0 * math.pi / 30  # rad/s, region 1 1/2 -> 2 (VS_Rgn2Sp)


class _Uniform1D:
    """Plain-Python linear interpolation on a uniform grid, clamped at the ends."""

    def __init__(self, x: np.ndarray, y: np.ndarray, n: int = 400):
        xu = np.linspace(float(x[0]), float(x[-1]), n)
        self.x0, self.dx, self.n = float(xu[0]), float(xu[1] - xu[0]), n
        self.y = list(map(float, np.interp(xu, x, y)))

    def __call__(self, x: float) -> float:
        g = (x - self.x0) / self.dx
        if g <= 0.0:
            return self.y[0]
        if g >= self.n - 1:
            return self.y[-1]
        i = int(g)
        f = g - i
        return self.y[i] * (1 - f) + self.y[i + 1] * f


@dataclass
class Tuning:
    """Quantities derived from the tables and the spec (inspectable, used by tests)."""

    tsr_opt: float
    cp_opt: float
    k_omega2: float  # N m / (rad/s)^2, HSS
    kp_vs: float
    ki_vs: float
    rated_wind: float
    pitch_sched: np.ndarray
    kp_sched: np.ndarray
    ki_sched: np.ndarray
    wind_sched: np.ndarray  # operating schedule (steady) vs wind speed
    pitch_op: np.ndarray
    rotor_speed_op: np.ndarray
    thrust_op: np.ndarray
    min_pitch_ps: np.ndarray


def torque_law(gen_speed, k: float, p: ControllerParams):
    """Generator torque [N m] below rated at generator speed [rad/s] (scalar or array): regions 1,
    1 1/2 and 2 of the NREL 5 MW baseline controller (Jonkman et al. 2009, sec. 7.2)."""
    w1, w2 = p.cut_in_gen_speed, p.region2_gen_speed
    w = np.asarray(gen_speed, dtype=float)
    line = k * w2 * w2 * (w - w1) / (w2 - w1)
    return np.where(w <= w1, 0.0, np.where(w < w2, line, k * w * w))


def _below_rated_speed(
    tab: RotorTables, spec: TurbineSpec, p: ControllerParams, k: float, winds: np.ndarray
) -> np.ndarray:
    """Steady rotor speed at fine pitch where the aero torque meets the torque law (bisection),
    capped at the rated speed."""
    R, Ng, om_r = spec.rotor_radius, spec.gearbox_ratio, spec.rated_rotor_speed
    qa = 0.5 * spec.rho_air * math.pi * R**2 * winds**3
    lo, hi = np.full(winds.size, 1e-3), np.full(winds.size, om_r)
    for _ in range(48):
        mid = 0.5 * (lo + hi)
        f = qa * tab.lookup_many(mid * R / winds, p.min_pitch)[0] / mid - Ng * torque_law(
            mid * Ng, k, p
        )
        up = f > 0  # still accelerating: the equilibrium is faster
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    return 0.5 * (lo + hi)


def _aero_torque(tab: RotorTables, spec: TurbineSpec, v: float, om: float, beta: float) -> float:
    cp, _ = tab.lookup(om * spec.rotor_radius / v, beta)
    return 0.5 * spec.rho_air * math.pi * spec.rotor_radius**2 * v**3 * cp / om


def tune(tab: RotorTables, spec: TurbineSpec, p: ControllerParams) -> Tuning:
    """Derive torque and pitch gains and the operating schedule from the aero tables."""
    return pitch_gains(plant_schedule(tab, spec, p), spec, p)


def pitch_gains(
    plant: tuple[Tuning, list[float], list[float]], spec: TurbineSpec, p: ControllerParams
) -> Tuning:
    """The tuning with the pitch loop's gain schedule placed by ``p.omega_pc``, ``p.zeta_pc`` on
    the plant of :func:`plant_schedule` (which does not depend on them)."""
    t, a_sched, b_sched = plant
    Ng = spec.gearbox_ratio
    sched_kp, sched_ki = [], []
    for A, B in zip(a_sched, b_sched, strict=True):
        sched_kp.append(-(2 * p.zeta_pc * p.omega_pc + A) / (B * Ng))
        sched_ki.append(-(p.omega_pc**2) / (B * Ng))
    sched_kp = np.r_[sched_kp[0], sched_kp]
    sched_ki = np.r_[sched_ki[0], sched_ki]
    return replace(t, kp_sched=np.array(sched_kp), ki_sched=np.array(sched_ki))


def plant_schedule(
    tab: RotorTables, spec: TurbineSpec, p: ControllerParams
) -> tuple[Tuning, list[float], list[float]]:
    """(tuning without the pitch gains, A, B of the pitch loop's plant on the above-rated
    schedule): everything of :func:`tune` that ``p.omega_pc`` and ``p.zeta_pc`` do not change."""
    R, rho, Ng = spec.rotor_radius, spec.rho_air, spec.gearbox_ratio
    area = math.pi * R**2
    J = spec.drivetrain_inertia
    om_r = spec.rated_rotor_speed
    p_mech = spec.rated_power / spec.generator_efficiency
    # optimum at fine pitch, refined on a fine TSR grid
    lam = np.linspace(tab.grid_tsr[0], tab.grid_tsr[-1], 2000)
    cps = tab.lookup_many(lam, p.min_pitch)[0]
    i = int(np.argmax(cps))
    tsr_opt, cp_opt = float(lam[i]), float(cps[i])
    k = 0.5 * rho * area * R**3 * cp_opt / (tsr_opt**3 * Ng**3)
    # region 2.5 plant pole at the rated speed on the optimum TSR
    v25 = om_r * R / tsr_opt
    d = 1e-3 * om_r
    A25 = (
        _aero_torque(tab, spec, v25, om_r + d, p.min_pitch)
        - _aero_torque(tab, spec, v25, om_r - d, p.min_pitch)
    ) / (2 * d * J)
    kp_vs = (2 * p.zeta_vs * p.omega_vs + A25) * J / Ng**2
    ki_vs = p.omega_vs**2 * J / Ng**2
    # steady operating points vs wind speed
    betas = np.linspace(p.min_pitch, math.radians(35.0), 1401)
    winds = np.linspace(3.0, 30.0, 271)
    pitch_op, om_op, thrust_op = [], [], []
    # Cp over the pitch sweep for every wind at once (same values as scalar look-ups)
    om_w = _below_rated_speed(tab, spec, p, k, winds)
    lam_w = om_w * R / winds
    cp_wb = tab.lookup_many(np.array(lam_w)[:, None], betas[None, :])[0]
    for n, v in enumerate(winds.tolist()):
        om = float(om_w[n])
        lam_v = om * R / v
        cp_need = p_mech / (0.5 * rho * area * v**3)
        cpb = cp_wb[n]
        if cpb[0] <= cp_need:
            beta = p.min_pitch
        else:
            j = int(np.argmax(cpb < cp_need))  # first pitch below the needed Cp
            j = max(j, 1)
            b0, b1, c0, c1 = betas[j - 1], betas[j], cpb[j - 1], cpb[j]
            beta = float(b0 + (cp_need - c0) * (b1 - b0) / (c1 - c0))
        pitch_op.append(beta)
        om_op.append(om)
        thrust_op.append(0.5 * rho * area * v**2 * tab.lookup(lam_v, beta)[1])
    pitch_op, om_op, thrust_op = map(np.array, (pitch_op, om_op, thrust_op))
    above = pitch_op > p.min_pitch + 1e-6
    rated_wind = float(winds[np.argmax(above)]) if above.any() else float(winds[-1])
    # gain schedule on the above-rated branch
    sched_b, plant_a, plant_b = [], [], []  # the pitch loop plant A, B per point
    for v, beta in zip(winds[above], pitch_op[above], strict=True):
        db = math.radians(0.25)
        q_up = _aero_torque(tab, spec, v, om_r, beta + db)
        dtdb = (q_up - _aero_torque(tab, spec, v, om_r, beta - db)) / (2 * db)
        dtdw = (
            _aero_torque(tab, spec, v, om_r + d, beta) - _aero_torque(tab, spec, v, om_r - d, beta)
        ) / (2 * d)
        A, B = dtdw / J, dtdb / J
        if p.pc_const_power_pole:
            A += p_mech / (om_r * om_r * J)  # d(-Ng Q_gen)/d omega at constant power
        sched_b.append(beta)
        plant_a.append(A)
        plant_b.append(B)
    sched_b = np.r_[p.min_pitch, sched_b]
    # peak shaving: the smallest pitch keeping the thrust below ps_percent x the peak
    min_ps = np.full(winds.size, p.min_pitch)
    if p.ps_percent < 1.0:
        limit = p.ps_percent * thrust_op.max()
        for n, v in enumerate(winds):
            if thrust_op[n] <= limit:
                continue
            lam_v = om_op[n] * R / v
            ctb = tab.lookup_many(lam_v, betas)[1] * 0.5 * rho * area * v**2
            j = int(np.argmax(ctb <= limit))
            min_ps[n] = betas[j]
    return Tuning(
        tsr_opt, cp_opt, k, kp_vs, ki_vs, rated_wind, sched_b, np.empty(0), np.empty(0), winds,
        pitch_op, om_op, thrust_op, min_ps,
    ), plant_a, plant_b  # fmt: skip


class BuiltinController:
    """ROSCO-style controller stepping at the communication step (see the module docstring)."""

    def __init__(self, tab: RotorTables, spec: TurbineSpec, params: ControllerParams | None = None,
                 tuning: Tuning | None = None):  # fmt: skip
        """``tuning``: ``tune(tab, spec, params)`` when already derived (a study's cache)."""
        self.p = p = params or ControllerParams()
        self.spec = spec
        self.tuning = t = tune(tab, spec, p) if tuning is None else tuning
        self._kp = _Uniform1D(t.pitch_sched, t.kp_sched)
        self._ki = _Uniform1D(t.pitch_sched, t.ki_sched)
        self._minpitch = _Uniform1D(t.wind_sched, t.min_pitch_ps)
        self._pitch_op = _Uniform1D(t.wind_sched, t.pitch_op)
        self._om_op = _Uniform1D(t.wind_sched, t.rotor_speed_op)
        self.ng = spec.gearbox_ratio
        self.gen_rated = spec.rated_rotor_speed * self.ng
        self.tq_rated = spec.rated_generator_torque
        self.p_mech = spec.rated_power / spec.generator_efficiency
        if not (self._kp.x0 == self._ki.x0 and self._kp.dx == self._ki.dx):
            raise AssertionError("kp and ki schedules on one pitch grid")  # pragma: no cover
        self._w2 = p.region2_gen_speed
        self._slope15 = t.k_omega2 * self._w2**2 / (self._w2 - p.cut_in_gen_speed)
        self._set_dt(0.02)
        self.reset(8.0)

    def torque_law(self, gen_speed: float) -> float:
        """Below-rated generator torque at ``gen_speed`` (regions 1, 1 1/2, 2) [N m]."""
        return float(torque_law(gen_speed, self.tuning.k_omega2, self.p))

    def steady_guess(self, wind: float) -> tuple[float, float]:
        """(rotor speed, pitch) of steady operation at ``wind`` from the tuning schedule."""
        return self._om_op(wind), self._pitch_op(wind)

    def reset(self, wind: float, rotor_speed: float | None = None) -> None:
        """Initialise filters and integrators at steady operation for ``wind``."""
        om, beta = self.steady_guess(wind)
        if rotor_speed is not None:
            om = rotor_speed
        wg = om * self.ng
        self.gen_speed_f = wg
        self.wind_f = wind
        self.q_f = 0.0
        self.pitch = beta
        k_tq = float(torque_law(wg, self.tuning.k_omega2, self.p))
        self.torque = min(k_tq, self.p_mech / max(wg, 1e-3), self.p.max_torque)
        if beta > self.p.min_pitch + 1e-6:
            self.torque = min(self.p_mech / max(wg, 1e-3), self.p.max_torque)
        self.i_vs = self.torque
        self.i_pc = beta
        self.ss_f = 0.0

    def _set_dt(self, dt: float) -> None:
        """Filter factors and rate limits for the step ``dt`` (the parameters are fixed once the
        controller is built: its tuning is derived from them), and :meth:`step`'s constants."""
        p, t = self.p, self.tuning
        self._dt = dt
        self._a_lpf = 1.0 - math.exp(-p.lpf_corner * dt)
        self._a_we = 1.0 - math.exp(-p.we_corner * dt)
        self._a_fl = 1.0 - math.exp(-p.float_corner * dt)
        self._a_ss = 1.0 - math.exp(-p.ss_corner * dt)
        self._dtq_max = p.max_torque_rate * dt
        self._dpitch_max = p.max_pitch_rate * dt
        self._step_constants = (
            self._a_lpf, self._a_we, self._a_fl, self._a_ss, self._dtq_max, self._dpitch_max,
            p.ss_vs_gain, p.ss_pc_gain, p.min_gen_speed, p.cut_in_gen_speed, self._w2,
            self._slope15, t.k_omega2, p.max_torque, self.p_mech, t.ki_vs, t.kp_vs, p.max_pitch,
            p.kp_float, self.tq_rated, self.gen_rated,
        )  # fmt: skip

    def step(
        self, dt: float, gen_speed: float, wind_meas: float, fa_velocity: float
    ) -> tuple[float, float]:
        """Advance by dt with the measured generator speed [rad/s], rotor-effective wind [m/s]
        and hub fore-aft velocity [m/s]; return (generator torque [N m], pitch command [rad])."""
        if dt != self._dt:
            self._set_dt(dt)
        (a_lpf, a_we, a_fl, a_ss, dtq_max, dpitch_max, ss_vs_gain, ss_pc_gain, min_gen_speed,
         w1, w2, slope15, k_omega2, max_tq, p_mech, ki_vs, kp_vs, max_pitch, kp_float, tq_rated,
         gen_rated) = self._step_constants  # fmt: skip
        wgf = self.gen_speed_f
        wgf = self.gen_speed_f = wgf + a_lpf * (gen_speed - wgf)
        wind_f = self.wind_f
        wind_f = self.wind_f = wind_f + a_we * (wind_meas - wind_f)
        q_f = self.q_f
        q_f = self.q_f = q_f + a_fl * (fa_velocity - q_f)
        # min_pitch = self._minpitch(wind_f), written out
        mp = self._minpitch
        g = (wind_f - mp.x0) / mp.dx
        if g <= 0.0:
            min_pitch = mp.y[0]
        elif g >= mp.n - 1:
            min_pitch = mp.y[-1]
        else:
            i = int(g)
            f = g - i
            min_pitch = mp.y[i] * (1.0 - f) + mp.y[i + 1] * f
        # set-point smoothing (ROSCO)
        pitch, torque = self.pitch, self.torque
        dw = (
            (pitch - min_pitch) / 0.524 * ss_vs_gain
            - (tq_rated - torque) / tq_rated * ss_pc_gain
        ) * gen_rated
        ss_f = self.ss_f
        ss_f = self.ss_f = ss_f + a_ss * (dw - ss_f)
        # torque: PI between k w^2 and constant power
        ref_vs = gen_rated - (ss_f if ss_f > 0 else 0.0)
        if ref_vs < min_gen_speed:
            ref_vs = min_gen_speed
        e = wgf - ref_vs
        # regions 1, 1 1/2, 2 (torque_law, written out)
        if wgf <= w1:
            lo = 0.0
        elif wgf < w2:
            lo = slope15 * (wgf - w1)
        else:
            lo = k_omega2 * wgf * wgf
        hi = p_mech / wgf if wgf > 1e-3 else max_tq
        if hi > max_tq:
            hi = max_tq
        if lo > hi:
            lo = hi
        i_vs = self.i_vs + ki_vs * e * dt
        i_vs = self.i_vs = lo if i_vs < lo else (hi if i_vs > hi else i_vs)
        tq = kp_vs * e + i_vs
        tq = lo if tq < lo else (hi if tq > hi else tq)
        if tq > torque + dtq_max:
            tq = torque + dtq_max
        elif tq < torque - dtq_max:
            tq = torque - dtq_max
        self.torque = tq
        # pitch: gain-scheduled PI, then floating feedback, saturation, rate limit
        ref_pc = gen_rated - (ss_f if ss_f < 0 else 0.0)
        e = wgf - ref_pc
        # kp, ki = self._kp(pitch), self._ki(pitch): one grid position for both (same grid)
        s_kp, kpy, kiy = self._kp, self._kp.y, self._ki.y
        g = (pitch - s_kp.x0) / s_kp.dx
        if g <= 0.0:
            kp, ki = kpy[0], kiy[0]
        elif g >= s_kp.n - 1:
            kp, ki = kpy[-1], kiy[-1]
        else:
            i = int(g)
            f = g - i
            f1 = 1.0 - f
            kp = kpy[i] * f1 + kpy[i + 1] * f
            ki = kiy[i] * f1 + kiy[i + 1] * f
        i_pc = self.i_pc + ki * e * dt
        i_pc = self.i_pc = min_pitch if i_pc < min_pitch else (max_pitch if i_pc > max_pitch
                                                               else i_pc)  # fmt: skip
        b = kp * e + i_pc + kp_float * q_f
        b = min_pitch if b < min_pitch else (max_pitch if b > max_pitch else b)
        if b > pitch + dpitch_max:
            b = pitch + dpitch_max
        elif b < pitch - dpitch_max:
            b = pitch - dpitch_max
        self.pitch = b
        return tq, b

    def get_state(self) -> dict:
        keys = ("gen_speed_f", "wind_f", "q_f", "pitch", "torque", "i_vs", "i_pc", "ss_f")
        return {k: getattr(self, k) for k in keys}

    def set_state(self, s: dict) -> None:
        for k, v in s.items():
            setattr(self, k, v)
