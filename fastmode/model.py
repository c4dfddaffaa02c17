"""The coupled linear model per frequency: mean offset, impedance, responses to waves and wind.

    Z(w) X = F_wave(w) a + F_wind(w) u,
    Z = -w^2 (M + A(w)) - i w (B(w) + B_pto + B_moor + B_drag) + C + K_pto + K_moor - Z_aero(w)

on the 9 coordinates of the hydro FMU (capytaine's exp(-i w t)). The mean offset q_m solves
Q0 - (C + K_pto) q + F_moor(q) + F_aero(q) = 0 (Q0: buoyancy + weight at rest, F_moor the mooring
FMU's table, F_aero the steady thrust and shaft torque at the pose), and K_moor is MoorPy's
stiffness at q_m. Aerodynamic loads L = T [n; r x n] + Q_s [0; n] (thrust T along the shaft n at
the hub r, shaft torque Q_s): their small-signal part from ``fastmode.turbine`` with the apparent
wind dv = n.d du + U dn.d - dv_fa, dv_fa = [n; r x n] . u, dn = dtheta x n (d the wind's direction,
U its mean; the operating point is at the rotor-normal mean wind U n.d), plus the turn of the mean
load with the platform (T dtheta x n ...). Drag: ``fastmode.drag`` iterated to convergence.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from fastmode.drag import DragTerm
from fastmode.hydro import HydroFD, hydro_fd
from fastmode.mooring import Mooring
from fastmode.turbine import OperatingPoint, RotorResponse, ensemble_response, rotor_response
from hexsim_common.frames import rotation_matrix, skew
from hydro_fmu.database import HydroDatabase
from hydro_fmu.timedomain.reduction import (
    static_force_at_rest,  # Q0: the time domain's own definition
)

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]
N = 9


@dataclass
class Rotor:
    """The turbine's steady point, its closed loop, and where its loads act."""

    op: OperatingPoint
    spec: object  # TurbineSpec
    params: object  # ControllerParams
    direction: float  # rad, wind travel direction
    tables: object = None  # RotorTables
    controller: object = None  # the BuiltinController whose schedule gave the steady point
    # statistical linearisation: [(weight, OperatingPoint)] over the wind's distribution
    ensemble: list = field(default_factory=list)
    # variance weights of the order >= 2 parts of the steady curves ("thrust", "power", "pitch")
    residual: dict = field(default_factory=dict)
    free_wind: float = 0.0  # m/s, the mean wind along ``direction`` (op.wind: its rotor-normal)

    def response(self, omega: Array) -> RotorResponse:
        """Closed-loop transfer functions (the ensemble's mean when there is one)."""
        if self.ensemble:
            return ensemble_response(self.ensemble, self.spec, self.params, omega)
        return rotor_response(self.op, self.spec, self.params, omega)

    def geometry(self, pose: Array) -> tuple[Array, Array]:
        """(shaft axis n, hub arm r) in the global frame at ``pose``."""
        R = rotation_matrix(pose[3], pose[4], pose[5])
        return R @ np.asarray(self.spec.shaft_axis_body), R @ np.asarray(self.spec.hub_body)

    def normal(self, pose: Array) -> float:
        """n . d: the share of the wind normal to the rotor at ``pose`` (shaft tilt + pitch)."""
        d = np.array([np.cos(self.direction), np.sin(self.direction), 0.0])
        return float(self.geometry(pose)[0] @ d)

    def mean_loads(self, pose: Array) -> Array:
        """(6,) steady aero loads about the reference point at ``pose`` (fixed thrust, torque)."""
        n, r = self.geometry(pose)
        qs = self.op.gen_torque * self.spec.gearbox_ratio
        return np.r_[self.op.thrust * n, self.op.thrust * np.cross(r, n) + qs * n]


@dataclass
class Solution:
    """Everything one evaluation produces (responses per unit input on the model's grid)."""

    omega: Array
    weights_wave: Array  # (nw,) variance weights of the wave amplitude [m^2]
    weights_wind: Array  # (nw,) variance weights of the rotor-effective wind [(m/s)^2]
    mean_pose: Array  # (9,)
    x_wave: CArray  # (nw, 9) per unit wave amplitude
    x_wind: CArray  # (nw, 9) per unit rotor-effective wind
    impedance: CArray  # (nw, 9, 9)
    hydro: HydroFD
    pto_damping: Array
    pto_stiffness: Array
    mooring_stiffness: Array
    rotor: Rotor | None = None
    response: RotorResponse | None = None
    drag_damping: Array = field(default_factory=lambda: np.zeros((N, N)))
    drag_iterations: int = 0
    # the thrust's nonlinear (Wiener-Hermite order >= 2) part as a third independent source:
    # response per unit thrust (nw, 9) and its variance weights [N^2]
    x_res: CArray | None = None
    weights_res: Array | None = None
    extra: dict = field(default_factory=dict)

    def sources(self) -> list[tuple[str, CArray, Array]]:
        """(name, response (nw, 9), variance weights (nw,)) of the independent inputs."""
        out = [("wave", self.x_wave, self.weights_wave), ("wind", self.x_wind, self.weights_wind)]
        if self.x_res is not None:
            out.append(("thrust_nl", self.x_res, self.weights_res))
        return out


def mean_offset(
    q0: Array,
    C: Array,
    kpto: Array,
    mooring: Mooring,
    rotor: Rotor | None,
    tol: float = 1e-9,
    sigma: Array | None = None,
) -> Array:
    """Static equilibrium q (9,) by Newton iterations (mooring Jacobian from its table); with
    ``sigma`` (6,) the mooring load is its mean over Gaussian motions of those stds."""
    q = np.zeros(N)

    def residual(q):
        f = q0 - (C + kpto) @ q
        moor = mooring.loads(q[:6]) if sigma is None else mooring.mean_loads(q[:6], sigma)
        ext = moor + (rotor.mean_loads(q[:6]) if rotor else 0.0)
        f[:6] += ext
        return f

    for _ in range(30):
        r = residual(q)
        K = C + kpto
        K[:6, :6] = K[:6, :6] + mooring._table_stiffness(q[:6])
        dq = np.linalg.solve(K, r)
        q = q + dq
        if np.max(np.abs(dq)) < tol * (1 + np.max(np.abs(q))) or np.max(np.abs(dq)) < 1e-10:
            break
    return q


def mean_pose(
    db: HydroDatabase, hy: HydroFD, pto_stiffness: Array, mooring: Mooring, rotor: Rotor | None
) -> Array:
    """The static equilibrium (9,) of :func:`solve` (its first step) on its own."""
    kpto = np.zeros((N, N))
    kpto[6:, 6:] = np.diag(pto_stiffness)
    return mean_offset(static_force_at_rest(db, hy.jacobian), hy.stiffness, kpto, mooring, rotor)


def aero_matrices(rotor: Rotor, resp: RotorResponse, pose: Array, omega: Array):
    """(Z_aero (nw, 9, 9), F_wind (nw, 9)): aero loads = Z_aero X + F_wind du."""
    n, r = rotor.geometry(pose)
    d = np.array([np.cos(rotor.direction), np.sin(rotor.direction), 0.0])
    b = np.r_[n, np.cross(r, n)]  # thrust direction / hub fore-aft velocity map
    c = np.r_[0.0, 0.0, 0.0, n]  # shaft torque
    g = np.r_[0.0, 0.0, 0.0, np.cross(n, d)]  # d(n.d)/dtheta
    T = rotor.op.thrust
    qs = rotor.op.gen_torque * rotor.spec.gearbox_ratio
    U = rotor.free_wind or rotor.op.wind
    kgeo = np.zeros((6, 6))  # the mean load turned with the platform: dL = -[skew(.)] dtheta
    kgeo[0:3, 3:6] = -T * skew(n)
    kgeo[3:6, 3:6] = -T * skew(np.cross(r, n)) - qs * skew(n)
    miw = -1j * omega
    hv = b[None, :] * resp.thrust_v[:, None] + c[None, :] * resp.shaft_v[:, None]  # (nw, 6)
    hfa = b[None, :] * resp.thrust_fa[:, None] + c[None, :] * resp.shaft_fa[:, None]
    dv_dx = U * g[None, :] - miw[:, None] * b[None, :]  # dv per X (nw, 6)
    z = np.zeros((len(omega), N, N), dtype=complex)
    z[:, :6, :6] = (
        np.einsum("wi,wj->wij", hv, dv_dx)
        + np.einsum("wi,j->wij", hfa * miw[:, None], b)
        + kgeo[None]
    )
    f = np.zeros((len(omega), N), dtype=complex)
    f[:, :6] = hv * float(n @ d)  # the rotor-normal part of the wind
    return z, f


def solve(
    db: HydroDatabase,
    omega: Array,
    heading: float,
    weights_wave: Array,
    weights_wind: Array,
    pto_damping: Array,
    pto_stiffness: Array,
    mooring: Mooring,
    rotor: Rotor | None = None,
    drag: DragTerm | None = None,
    drag_tol: float = 1e-3,
    max_iter: int = 30,
    hydro: HydroFD | None = None,
    weights_res: Array | None = None,
    mooring_statistics: bool = False,
) -> Solution:
    """Mean offset, impedance and responses (see the module docstring). ``mooring_statistics``:
    a second pass with the mooring's load and stiffness averaged over the first pass's motion
    (statistical linearisation of the catenary; random seas/wind only). Off by default: on the
    baseline with wind it brings the mean surge from +1.1 % to -0.3 % of the time domain's and
    the surge std from -29 % to -28 % (measured with the turbine's default tuning)."""
    hy = hydro if hydro is not None else hydro_fd(db, omega, heading)
    kpto, bpto = np.zeros((N, N)), np.zeros((N, N))
    kpto[6:, 6:] = np.diag(pto_stiffness)
    bpto[6:, 6:] = np.diag(pto_damping)
    q0 = static_force_at_rest(db, hy.jacobian)
    qm = mean_offset(q0, hy.stiffness, kpto, mooring, rotor)
    args = (db, omega, weights_wave, weights_wind, pto_damping, pto_stiffness, mooring, rotor,
            drag, drag_tol, max_iter, hy, weights_res, kpto, bpto)  # fmt: skip
    sol = _respond(qm, mooring.stiffness(qm[:6]), *args)
    random = weights_wind.sum() > 0 or weights_wave.sum() > 0
    if mooring_statistics and random:
        # the catenary is nonlinear: its mean load and stiffness averaged over the motion
        sig = np.sqrt(sum((np.abs(x[:, :6]) ** 2 * w[:, None]).sum(axis=0)
                          for _, x, w in sol.sources()))  # fmt: skip
        qm = mean_offset(q0, hy.stiffness, kpto, mooring, rotor, sigma=sig)
        k = mooring.stiffness(qm[:6]) + mooring.stiffness_correction(qm[:6], sig)
        sol = _respond(qm, k, *args)
        sol.extra["motion_std_for_mooring"] = sig
    return sol


def _solve(z: CArray, *forces: CArray | None) -> list[CArray | None]:
    """z x = f per frequency for every force (nw, 9) given (None: None), one factorisation."""
    given = [f for f in forces if f is not None]
    x = np.linalg.solve(z, np.stack(given, axis=-1))
    it = iter(range(len(given)))
    return [None if f is None else x[..., next(it)] for f in forces]


def _respond(
    qm,
    kmoor6,
    db,
    omega,
    weights_wave,
    weights_wind,
    pto_damping,
    pto_stiffness,
    mooring,
    rotor,
    drag,
    drag_tol,
    max_iter,
    hy,
    weights_res,
    kpto,
    bpto,
) -> Solution:
    """Impedance about ``qm`` with the mooring stiffness ``kmoor6``, and the responses."""
    kmoor = np.zeros((N, N))
    kmoor[:6, :6] = kmoor6
    bmoor = np.zeros((N, N))
    bmoor[:6, :6] = mooring.damping
    w2 = omega[:, None, None] ** 2
    z0 = (
        -w2 * (hy.mass + hy.added_mass)
        - 1j * omega[:, None, None] * (hy.damping + bpto + bmoor)
        + (hy.stiffness + kpto + kmoor)[None]
    )
    f_wind = np.zeros((len(omega), N), dtype=complex)
    resp = None
    if rotor is not None:
        resp = rotor.response(omega)
        z_aero, f_wind = aero_matrices(rotor, resp, qm, omega)
        z0 = z0 - z_aero
    f_res = None
    if rotor is not None and weights_res is not None:
        n, r = rotor.geometry(qm[:6])
        f_res = np.zeros((len(omega), N), dtype=complex)
        f_res[:, :6] = np.r_[n, np.cross(r, n)]
    bdrag = np.zeros((N, N))
    f_wave = hy.excitation
    it = 0
    z = z0
    x_wave, x_wind, x_res = _solve(z, f_wave, f_wind, f_res)
    if drag is not None:
        sigma = np.zeros(len(drag.coeff))
        for it in range(1, max_iter + 1):
            others = [(x_wind, weights_wind)] + ([] if x_res is None else [(x_res, weights_res)])
            new = drag.sigma(omega, x_wave, weights_wave, others)
            change = np.max(np.abs(new - sigma)) / max(np.max(new), 1e-12)
            sigma = 0.5 * (sigma + new) if it > 1 else new  # relaxed fixed point
            bdrag = drag.damping(sigma)
            z = z0 - 1j * omega[:, None, None] * bdrag[None]
            f_wave = hy.excitation + drag.excitation(sigma)
            x_wave, x_wind, x_res = _solve(z, f_wave, f_wind, f_res)
            if change < drag_tol:
                break
    return Solution(
        omega, weights_wave, weights_wind, qm, x_wave, x_wind, z, hy,
        np.asarray(pto_damping, float), np.asarray(pto_stiffness, float), kmoor[:6, :6],
        rotor, resp, bdrag, it, x_res, weights_res,
    )  # fmt: skip
