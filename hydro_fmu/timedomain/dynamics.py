"""Time-domain dynamics of the platform with three hinged flaps: the Cummins equation in 9 DOFs.

Coordinates q = (x, y, z, roll, pitch, yaw, theta1, theta2, theta3), velocities u = (v, omega,
theta_dot) (see ``kinematics``), the 24-DOF hydro database reduced to them through J(q = 0)
(``reduction``), and the model is

    (M + A_inf) du/dt + int_0^t K(t - s) u(s) ds = Q0 - C q + F_exc(t) + F_pto + F_ext [+ F_drag]
    dq/dt = u

with Q0 the generalised hydrostatic + gravity force at rest (balancing the mooring pull at rest)
and C = -dQ/dq at rest the linear restoring matrix (default); the nonlinear option replaces
Q0 - C q by the exact Q(q) of the statics code (pressure over the wetted surface at the pose)
and dq/dt = u by the exact Euler-angle rates. F_ext: the external loads (mooring, aero) — 6-vectors
in the global frame about the platform reference point — act on u_1..u_6; the PTO torque of flap
i acts on theta_i alone; optional quadratic drag F_drag,k = -c_k u_k |u_k| per DOF; the Morison
drag of the hull members and flaps (``morison``) evaluated at each sub-step's start and held
over it (so the exact linear step is kept).
Held flaps (PTO angle mode with ``hold``) are a kinematic constraint: theta_i = theta_set,i,
no acceleration (M + A_inf inverted over the platform's DOFs only), the PTO torque the reaction
(M + A_inf) du/dt - F on theta_i that holds the flap.

Radiation memory: a fitted state-space system x_r' = A_r x_r + B_r u, memory force C_r x_r (see
``radiation``), plus direct convolution for pairs whose fit is poor (or for all pairs on request).

Integration at a fixed internal step h: ceil(dt / h_int) equal sub-steps per communication step
dt, never longer than the requested internal step h_int. The state X = (q, u,
e, x_r), with e the integral of the flap angle errors of the angle-hold PTO. When the model is
linear over a step (linear hydrostatics, no drag, flaps inside their end stops) the step is exact:
X(t + h) = Phi X(t) + G0 f(t) + G1 f(t + h), with the forcing f taken linear over the step
(first-order hold, ``integrators``; in modal coordinates by default). Otherwise classical RK4
on the same continuous equations, with enough sub-steps for the end-stop stiffness; with the
nonlinear hydrostatics the exact Q(q) is evaluated once per sub-step, at its start q_k, and the
stages use Q(q_k) - C (q - q_k) (``Options.statics_update`` "step"; "stage": exact at each stage).
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hexsim_common.errors import HexsimInputError, check_finite_array
from hexsim_common.logs import get_logger
from hydro_fmu.timedomain import kinematics as kin
from hydro_fmu.timedomain.integrators import (
    ModalBasis,
    ModalStep,
    first_order_hold,
    modal_basis,
    modal_step,
    rk4_substeps,
)
from hydro_fmu.timedomain.morison import MorisonDrag
from hydro_fmu.timedomain.pto import PTOSettings, stop_torque
from hydro_fmu.timedomain.radiation import RadiationModel, fit_radiation
from hydro_fmu.timedomain.reduction import FLAPS, N, ReducedModel, pto_matrices
from hydro_fmu.timedomain.waves import (
    ExcitationSeries,
    WaveField,
    excitation_coefficients,
    none_waves,
)

Array = NDArray[np.float64]
log = get_logger("hydro.dynamics")
_NO_STOP = (0.0, 0.0, 0.0)  # the end-stop torques inside the stops
# the output buffer: X[:2N+3] (q, u, e), then from these offsets acc (N), PTO torques (3),
# PTO powers (3), eta, end-stop torques (3)
_OB_ACC, _OB_TAU, _OB_POW = 2 * N + 3, 3 * N + 3, 3 * N + 6
_OB_ETA, _OB_STOP, _OB_N = 3 * N + 9, 3 * N + 10, 3 * N + 13
_PACK_TAIL = struct.Struct("10d").pack_into  # tau, power, eta, stop into the buffer's tail
_PACK_TAIL7 = struct.Struct("7d").pack_into  # power, eta, stop (held flaps: tau from the step)


@dataclass
class Options:
    """Options of the time-domain model."""

    dt: float = 0.02  # internal step [s] (sub-steps of a communication step)
    radiation: str = "ss"  # "ss" (state space, convolution for poor fits) or "conv"
    hydrostatics: str = "linear"  # "linear" or "nonlinear"
    drag: Array = field(default_factory=lambda: np.zeros(N))  # quadratic drag per DOF
    integrator: str = "auto"  # "auto" (exact when linear, else RK4) or "rk4"
    # optional linear restoring of external origin (e.g. a linearised mooring) on u_1..u_6, in
    # the implicit linear part; the FMU leaves it zero (its mooring loads come as inputs)
    external_stiffness: Array = field(default_factory=lambda: np.zeros((6, 6)))
    fit_kwargs: dict = field(default_factory=dict)
    # the exact step in the modal coordinates of the linear system (O(n) per step instead of a
    # dense n x n product; the same step to round-off, ~1e-12 relative); False: dense
    modal: bool = True
    # nonlinear hydrostatics in RK4: "step" evaluates the exact Q(q) once per sub-step, at its
    # start q_k, and the stages take Q(q_k) - C (q - q_k) (C the linear restoring at rest);
    # "stage": the exact Q(q) at every stage (4 evaluations per sub-step instead of 1)
    statics_update: str = "step"


class HydroDynamics:
    """The platform + flaps time-domain model: step it, read its outputs, save/restore it."""

    def __init__(
        self,
        model: ReducedModel,
        waves: WaveField | None = None,
        pto: PTOSettings | None = None,
        options: Options | None = None,
        nonlinear_force: Callable[[Array], Array] | None = None,
        radiation_model: RadiationModel | None = None,
        morison: MorisonDrag | None = None,
    ):
        self.model = model
        self.morison = morison
        self.opt = options or Options()
        self.pto = pto or PTOSettings()
        self.nonlinear_force = nonlinear_force
        if self.opt.hydrostatics not in ("linear", "nonlinear"):
            raise HexsimInputError(
                "hydrostatics", f"linear or nonlinear, got {self.opt.hydrostatics!r}"
            )
        if self.opt.hydrostatics == "nonlinear" and nonlinear_force is None:
            raise HexsimInputError("hydrostatics", "nonlinear needs the statics code's Q(q)")
        if self.opt.statics_update not in ("step", "stage"):
            raise HexsimInputError(
                "statics_update", f"step or stage, got {self.opt.statics_update!r}"
            )
        self._q_last: tuple | None = None  # (q, Q(q) - (Q0 - C q)) of the last evaluation
        # (q at the end of the last RK4 sub-step, its h, Q(q) - (Q0 - C q) at its start)
        self._st_chain: tuple | None = None
        if self.opt.radiation not in ("ss", "conv"):
            raise HexsimInputError("radiation", f"ss or conv, got {self.opt.radiation!r}")
        self._warned_substeps = False
        self.drag = np.broadcast_to(np.asarray(self.opt.drag, dtype=float), (N,)).copy()
        minf = model.mass + model.added_mass_inf
        self.minv = np.linalg.inv(minf)

        def fit(**kw):
            return fit_radiation(
                model.irf_time, model.irf, model.omega, model.damping, model.added_mass,
                model.added_mass_inf, np.diag(minf), **kw,
            )  # fmt: skip

        self.rad = radiation_model or fit(
            force_convolution=self.opt.radiation == "conv", **self.opt.fit_kwargs
        )
        self._assemble()
        if radiation_model is None and self.rad.n_states and not self._stable():
            # the wave-band weighting of the residues can cost passivity beyond the data
            log.warning("weighted radiation fit destabilises the model: refitting unweighted")
            self.rad = fit(**{**self.opt.fit_kwargs, "residue_bands": ()})
            self._assemble()
        if self.rad.n_states and not self._stable():
            # the fit is not passive enough to keep the coupled system stable: convolve instead
            log.warning("state-space radiation destabilises the model: using convolution")
            self.rad = fit(force_convolution=True, ss_prior=False)
            self._assemble()
        self._convs: dict[float, object] = {}  # sub-step -> its Convolution (kernel at that step)
        self.conv = self._convolution_at(self.opt.dt)
        self.set_waves(waves or none_waves())
        self.reset()

    def _convolution_at(self, h: float):
        """The radiation convolution whose kernel is matched at the sub-step h (cached; None
        without convolved pairs)."""
        key = round(h, 12)
        if key not in self._convs:
            self._convs[key] = self.rad.convolution(h)
        return self._convs[key]

    def _use_substep(self, h: float) -> None:
        """Switch the convolution to the kernel of sub-step h, its velocity history resampled
        (linearly) onto the new step's grid: the memory force is right at any sub-step."""
        old = self.conv
        if old is None or abs(old.dt - h) <= 1e-12 * h:
            return
        new = self._convolution_at(h)
        m = np.arange(len(new.hist)) * (h / old.dt)
        src = np.arange(len(old.hist))
        hist = np.stack([np.interp(m, src, old.hist[:, j]) for j in range(old.hist.shape[1])], 1)
        hist[m > src[-1]] = 0.0  # beyond the old memory: at rest
        new.set_state(hist)
        self.conv = new

    # -- assembly ---------------------------------------------------------------------------------
    def _assemble(self) -> None:
        m, p = self.model, self.pto
        nr = self.rad.n_states
        self.nx = nx = 2 * N + 3 + nr
        self.iq, self.iu = slice(0, N), slice(N, 2 * N)
        self.ie, self.ir = slice(2 * N, 2 * N + 3), slice(2 * N + 3, nx)
        kp, bp = pto_matrices(p)
        _, _, ki = p.linear_matrices()
        # held flaps (PTO angle mode with hold): locked at their set angles, a kinematic
        # constraint: no acceleration of theta_i (the mass matrix inverted over the free DOFs
        # only), q_i = theta_set from the start, the PTO torque the reaction that holds them
        self._held = p.held
        minf = m.mass + m.added_mass_inf
        self.minv = np.linalg.inv(minf)
        if self._held:
            self.minv = np.zeros((N, N))
            self.minv[:6, :6] = np.linalg.inv(minf[:6, :6])
        A = np.zeros((nx, nx))
        A[self.iq, self.iu] = np.eye(N)
        cext = np.zeros((N, N))
        cext[:6, :6] = self.opt.external_stiffness
        A[self.iu, self.iq] = -self.minv @ (m.stiffness + kp + cext)
        A[self.iu, self.iu] = -self.minv @ bp
        A[self.iu, self.ie] = -self.minv[:, FLAPS] * ki[None, :]
        A[self.iu, self.ir] = -self.minv @ self.rad.c
        if not self._held:
            A[self.ie, 6:9] = np.eye(3)
        A[self.ir, self.ir] = self.rad.a
        A[self.ir, self.iu] = self.rad.b
        # forcing f = (generalised force (9), theta_set (3))
        B = np.zeros((nx, N + 3))
        B[self.iu, :N] = self.minv
        if not self._held:
            B[self.ie, N:] = -np.eye(3)
        self.A, self.B = A, B
        # held: the reaction torque tau = (M + A_inf) acc - F on the flaps, F = f - C q - C_r x_r
        # the generalised force besides the PTO: tau = r_x X + r_f f (acc = A[u] X + M^-1 f)
        self._r_x = self._r_f = None
        if self._held:
            r_x = minf[FLAPS] @ A[self.iu]
            r_x[:, self.iq] += m.stiffness[FLAPS]
            r_x[:, self.ir] += self.rad.c[FLAPS]
            r_f = minf[FLAPS] @ self.minv
            r_f[:, FLAPS] -= np.eye(3)
            self._r_x, self._r_f = r_x, r_f
        self._a_u = np.ascontiguousarray(A[self.iu])
        self._v = np.zeros(nx + 2 * (N + 3))
        self._v[nx + N : nx + N + 3] = self._theta_set_init(p)
        self._v[nx + 2 * N + 3 :] = self._theta_set_init(p)
        self._exc_cache = None
        # the outputs, two buffers (the current one and the one the next step writes)
        self._obs = [np.zeros(_OB_N), np.zeros(_OB_N)]
        self._oi = 0
        self._ob_mem = [memoryview(b) for b in self._obs]
        self._ob_u = [b[N : 2 * N] for b in self._obs]
        self._ob_thue = [b[6 : 2 * N + 3] for b in self._obs]  # theta, u, e
        self._fexc: Array = np.zeros(N)
        self.kp_lin, self.bp_lin, self.ki_lin = (
            kp[FLAPS, FLAPS].diagonal(),
            bp[FLAPS, FLAPS].diagonal(),
            ki,
        )
        self._set_point = np.r_[np.zeros(6), p.set_point_torque()]
        self._theta_set = p.angle_set.copy() if p.mode == "angle" else np.zeros(3)
        # a locked flap does not reach its stops (nor would they move it)
        self._has_stops = bool(np.any(p.stop_stiffness > 0)) and not self._held
        self._nonlinear = self.opt.hydrostatics == "nonlinear" or bool(np.any(self.drag > 0))
        self._disc: dict[float, Array] = {}
        self._steps: dict[float, tuple] = {}  # dt -> (n, h, [Phi | G0 | G1] or None, modal)
        self._basis: ModalBasis | None | bool = False  # False: not computed yet
        self._s: Array | None = None  # the state in modal coordinates, when it is current
        # constant generalised force (Q0 + PI set point) and its buffer with the external load
        self._f_base = self.model.static_force + self._set_point
        self._f_const = self._f_base.copy()
        self._f_base6, self._f_const6 = self._f_base[:6], self._f_const[:6]
        self._theta_stop = float(p.theta_stop)
        self._pto_lin = (
            self._set_point[6:9].tolist(),
            self.kp_lin.tolist(),
            self.bp_lin.tolist(),
            ki.tolist(),
        )
        # stiffest flap mode inside the stops, for the RK4 sub-step count
        inert = np.diag(self.model.mass + self.model.added_mass_inf)[6:9]
        self._w_stop = float(np.sqrt(np.max((p.stop_stiffness + self.kp_lin) / inert)))

    @staticmethod
    def _theta_set_init(p: PTOSettings) -> Array:
        """The set angles in the forcing of the PI's integrators (zero when held: no PI)."""
        return p.angle_set.copy() if p.mode == "angle" and not p.held else np.zeros(3)

    def _stable(self) -> bool:
        """Are all modes of the linear model damped? (DOFs without restoring, e.g. surge, get
        a tiny spring for the test, so that their double zero eigenvalue does not count.)"""
        a = self.A.copy()
        stiff = np.diag(self.model.stiffness)
        inert = np.diag(self.model.mass + self.model.added_mass_inf)
        soft = np.diag(np.where(stiff <= 1e-9 * np.max(np.abs(stiff)), 1e-4 * inert, 0.0))
        a[self.iu, self.iq] -= self.minv @ soft
        if self._held:  # the held flaps' q, u and e only drive the rest: their zeros dropped
            keep = np.ones(self.nx, dtype=bool)
            keep[np.r_[6:9, N + 6 : N + 9, 2 * N : 2 * N + 3]] = False
            a = a[np.ix_(keep, keep)]
        return bool(np.max(np.linalg.eigvals(a).real) < 1e-7)

    def _discrete(self, h: float) -> Array:
        """[Phi | G0 | G1] of the exact first-order-hold step of length h (cached)."""
        key = round(h, 12)
        if key not in self._disc:
            self._disc[key] = first_order_hold(self.A, self.B, h)
        return self._disc[key]

    def set_waves(self, waves: WaveField) -> None:
        m = self.model
        coeff = excitation_coefficients(waves, m.omega, m.headings, m.excitation)
        self.waves = waves
        extra = None
        if self.morison is not None:  # its wave velocities in the excitation's product
            self.morison.set_waves(waves.omega, waves.amplitude, waves.heading, waves.ramp)
            extra = self.morison.wave_rows
        self.exc = ExcitationSeries(waves, coeff, extra)
        self._exc_cache = None

    # -- state ------------------------------------------------------------------------------------
    @property
    def X(self) -> Array:
        """The state (q, u, e, x_r). Read-only while the modal coordinates hold it."""
        if self._X is None:
            self._X = self._basis.rec @ self._s
            self._X.flags.writeable = False
        return self._X

    @X.setter
    def X(self, value: Array) -> None:
        self._X = value
        self._s = None

    def reset(self, q0: Array | None = None, u0: Array | None = None, t0: float = 0.0) -> None:
        """Start from (q0, u0) at t0 (zero by default); held flaps at their set angles, at rest."""
        self.X = np.zeros(self.nx)
        if q0 is not None:
            self.X[self.iq] = q0
        if u0 is not None:
            self.X[self.iu] = u0
        if self._held:
            self.X[6:9] = self.pto.angle_set
            self.X[N + 6 : N + 9] = 0.0
        self._st_chain = None
        self.t = float(t0)
        if self.conv is not None:
            self.conv.set_state(np.zeros_like(self.conv.hist))
            self.conv.hist[0] = self.X[self.iu]
        self.f_ext = np.zeros(6)
        self._update_outputs(self.f_ext)

    def get_state(self) -> dict:
        st = {"X": self.X.copy(), "t": self.t, "f_ext": self.f_ext.copy(), "out": dict(self.out)}
        # the published outputs (the next step's drag starts from their velocity)
        st["pub"] = (self._obs[self._oi].copy(), self._fexc.copy())
        if self._s is not None:
            st["modal"] = (self._basis.serial, self._s.copy(), list(self._s_th))
        if self.conv is not None:
            st["conv"] = (self.conv.dt, self.conv.get_state())
        # the excitation reused by the next step and the phasors it will be rotated from
        st["exc"] = (self._exc_cache, self.exc.get_state())
        st["statics"] = self._st_chain
        return st

    def set_state(self, st: dict) -> None:
        self.X = np.array(st["X"], dtype=float)
        md = st.get("modal")
        if md is not None and self._basis is False:  # a fresh instance: the same basis
            self._basis = modal_basis(self.A)
        if md is not None and isinstance(self._basis, ModalBasis) and md[0] == self._basis.serial:
            self._s, self._s_th = md[1].copy(), list(md[2])
        self.t = float(st["t"])
        self.f_ext = np.array(st["f_ext"], dtype=float)
        self.out = dict(st["out"])
        pub = st.get("pub")
        if pub is not None:
            if len(pub) == 2:  # (output buffer, excitation)
                self._obs[self._oi][:] = pub[0]
                self._fexc = np.array(pub[1], dtype=float)
            else:  # an earlier version's (X, acc, tau, power, eta, excitation, stop)
                self._write_outputs(pub[0], pub[1], pub[2], pub[3], pub[4], pub[5], pub[6])
            self._out = dict(st["out"])
        if self.conv is not None:
            h, hist = st["conv"]
            self.conv = self._convolution_at(h)
            self.conv.set_state(hist)
        self._st_chain = st.get("statics")
        # the excitation state only if it is of these waves (not after set_waves)
        if "exc" in st and self.exc.set_state(st["exc"][1]):
            self._exc_cache = st["exc"][0]

    # -- forces -----------------------------------------------------------------------------------
    def _const_force(self, f_ext: Array) -> Array:
        """Generalised forces constant over a step: Q0, external loads, PI set point, memory."""
        f = self.model.static_force + self._set_point
        f = f.copy()
        f[:6] += f_ext
        if self.conv is not None:
            f -= self.conv.force()
        return f

    def _statics(self, q: Array) -> Array:
        """Q(q) - (Q0 - C q): the exact hydrostatics beyond the linear model (the last
        evaluation reused at the same q: the outputs' end state is the next step's start)."""
        last = self._q_last
        if last is not None and np.array_equal(last[0], q):
            return last[1]
        dq = self.nonlinear_force(q) - (self.model.static_force - self.model.stiffness @ q)
        self._q_last = (np.array(q, dtype=float), dq)
        return dq

    def _nonlinear_force(self, X: Array, statics: Array | None = None) -> Array:
        """Generalised force beyond the linear model at state X (drag, stops, exact statics;
        ``statics``: that of the exact statics, if given)."""
        q, u = X[self.iq], X[self.iu]
        f = np.zeros(N)
        if self._has_stops:
            f[6:9] += stop_torque(q[6:9], u[6:9], self.pto)
        if np.any(self.drag):
            f -= self.drag * u * np.abs(u)
        if self.opt.hydrostatics == "nonlinear":
            f += self._statics(q) if statics is None else statics
        return f

    def _rhs(self, X: Array, fvec: Array, statics: Array | None = None) -> Array:
        d = self.A @ X + self.B[:, :N] @ (fvec[:N] + self._nonlinear_force(X, statics))
        d[self.ie] -= fvec[N:]
        if self.opt.hydrostatics == "nonlinear":
            q, u = X[self.iq], X[self.iu]
            d[3:6] = kin.qdot_from_u(q, u)[3:6]
        return d

    # -- stepping ---------------------------------------------------------------------------------
    def _excitation(self, t: float, h: float, n: int) -> tuple[Array, Array]:
        """F_exc and eta at t + k h, k = 0..n; the start is reused from the previous step."""
        if n == 1:
            if self._exc_cache is not None and self._exc_cache[0] == t:
                f0, e0 = self._exc_cache[1], self._exc_cache[2]
            else:
                f0, e0 = self.exc.at(t)
            f1, e1 = self.exc.at_next(t, h)
            self._exc_cache = (t + h, f1, e1)
            return (f0, f1), (e0, e1)
        fg, eg = self.exc.on_grid(t, h, n)
        self._exc_cache = (t + n * h, fg[-1], float(eg[-1]))
        return fg, eg

    def _step_setup(self, dt: float) -> tuple:
        """(n, h, [Phi | G0 | G1] or None, its ModalStep or None, that one's buffers) of a
        communication step dt (cached per dt)."""
        n, h = self._substeps(dt)
        exact = self.opt.integrator == "auto" and not self._nonlinear
        P = self._discrete(h) if exact else None
        ms = None
        if P is not None and n == 1 and self.conv is None and self.opt.modal:
            if self._basis is False:
                self._basis = modal_basis(self.A)
            if self._basis is not None:
                extra = None if self._r_x is None else (self._r_x, self._r_f)
                ms = modal_step(self._basis, P, h, self._a_u, self.minv, extra=extra)
        st = self._steps[dt] = (n, h, P, ms, None if ms is None else self._modal_buffers(ms))
        return st

    def step(self, t: float, dt: float, f_ext: Array) -> None:
        """Advance from t to t + dt with the external load f_ext (6,) held over the step."""
        f_ext = np.asarray(f_ext, dtype=float)
        if not math.isfinite(f_ext.dot(f_ext)):  # a non-finite load makes it non-finite
            check_finite_array("external load", f_ext)
        st = self._steps.get(dt) or self._step_setup(dt)
        if st[0] == 1 and st[2] is not None and self.conv is None:
            if st[3] is not None:
                self._step_modal1(t, dt, st[1], st[3], st[4], f_ext)
            else:
                self._step_exact1(t, dt, st[1], st[2], f_ext)
            return
        n, h = st[0], st[1]
        self._use_substep(h)
        fconst = self._const_force(f_ext)
        fexc, eta = self._excitation(t, h, n)
        exact = self.opt.integrator == "auto" and not self._nonlinear
        P = self._discrete(h) if exact else None
        lim = self.pto.theta_stop
        nx, nf = self.nx, N + 3
        v = self._v
        for k in range(n):
            X0 = self.X
            np.add(fconst, fexc[k], out=v[nx : nx + N])
            np.add(fconst, fexc[k + 1], out=v[nx + nf : nx + nf + N])
            if self.morison is not None:  # the drag at the sub-step's start, held over it
                fd = self.morison.force(t + k * h, X0[self.iu])
                v[nx : nx + N] += fd
                v[nx + nf : nx + nf + N] += fd
            done = False
            if exact:
                v[:nx] = X0
                X1 = P @ v
                if (
                    not self._has_stops
                    or max(abs(X1[6]), abs(X1[7]), abs(X1[8]), abs(X0[6]), abs(X0[7]), abs(X0[8]))
                    < lim
                ):
                    self.X = X1
                    done = True
            if not done:
                self._rk4(X0, v[nx : nx + nf].copy(), v[nx + nf :].copy(), h)
            if self.conv is not None:
                self.conv.push(self.X[self.iu])
                if k + 1 < n:
                    fconst = self._const_force(f_ext)
        if not np.isfinite(self.X).all():
            raise FloatingPointError(f"the state diverged at t = {t + dt:.4g} s")
        self.t = t + dt
        self.f_ext = f_ext
        self._update_outputs(f_ext, fexc[-1], float(eta[-1]))

    def _forcing_into(
        self, t: float, h: float, f_ext: Array, at_t: Array, at_t1: Array
    ) -> tuple[Array, Array, float]:
        """Constant + excitation force at t into ``at_t`` and at t + h into ``at_t1`` (views of
        the step's input vector); returns (``at_t1``, F_exc(t + h), eta(t + h))."""
        fc = self._f_const
        np.add(self._f_base6, f_ext, out=self._f_const6)
        exc = self.exc
        ph = exc.phasor_at(t)  # exp(-i w t) of the excitation, if it is at t (the drag's)
        wave = None
        if self.morison is not None:
            if ph is None and not exc.empty:  # the excitation at t now: the drag's phasors too
                f0, e0 = exc.at(t)
                self._exc_cache, ph = (t, f0, e0), exc.phasor_at(t)
            wave = exc.extra_at(t)  # the drag's V = P z at t
        (f0, f1), (_, e1) = self._excitation(t, h, 1)
        np.add(fc, f0, out=at_t)
        np.add(fc, f1, out=at_t1)
        if self.morison is not None:  # the drag at t, held over the sub-step
            fd = self.morison.force(t, self._ob_u[self._oi], ph, wave)
            np.add(at_t, fd, out=at_t)
            np.add(at_t1, fd, out=at_t1)
        return at_t1, f1, e1

    def _u_now(self) -> Array:
        """The generalised velocity at the current time (that of the outputs)."""
        return self._ob_u[self._oi]

    def _modal_buffers(self, ms: ModalStep) -> tuple:
        """The buffers of a modal step: two of [s; f1] (the current step's and the next's), their
        complex views of s_diag and views of s, a complex scratch, the step's input vector b =
        [s_slow | f0 | theta_set | f1 | theta_set] and its views (s_slow, f0, f1)."""
        ns, n_s, nf = ms.basis.ns, ms.n_s, N + 3
        b = np.zeros(ns + 2 * nf)
        b[ns + N : ns + nf] = b[ns + nf + N :] = self._theta_set_init(self.pto)
        bufs = [np.zeros(ms.m.shape[0]), np.zeros(ms.m.shape[0])]
        cv = [x[ns:n_s].view(np.complex128) for x in bufs]
        views = [x[:n_s] for x in bufs]
        tmp = np.zeros(len(ms.mu), complex)
        return bufs, cv, views, tmp, b[:ns], b, b[ns : ns + N], b[ns + nf : ns + nf + N]

    def _step_modal1(
        self, t: float, dt: float, h: float, ms: ModalStep, mb: tuple, f_ext: Array
    ) -> None:
        """One exact sub-step without convolution in the modal coordinates s (see
        :class:`ModalStep`, ``mb`` its :meth:`_modal_buffers`); the same forcing, end-stop
        fallback and outputs as :meth:`_step_exact1`."""
        nf, ns, n_s = N + 3, ms.basis.ns, ms.n_s
        bufs, cv, views, tmp, b_slow, b, at_t, at_t1 = mb
        f, f1, e1 = self._forcing_into(t, h, f_ext, at_t, at_t1)
        s0, X0 = self._s, None
        if s0 is None:
            X0 = self._X
            s0 = ms.basis.proj @ X0
            self._s_th = X0[6:9].tolist()
        # the next buffer: never the one s0 is in
        k = 1 if s0 is views[0] else 0
        s1 = bufs[k]
        b_slow[:] = s0[:ns]
        np.dot(ms.m, b, out=s1)
        z0 = cv[1 - k] if s0 is views[1 - k] else s0[ns:n_s].view(np.complex128)
        np.multiply(ms.mu, z0, out=tmp)
        np.add(cv[k], tmp, out=cv[k])
        oi = 1 - self._oi
        ob = self._obs[oi]
        nout = ms.out.shape[0]
        np.dot(ms.out, s1, out=ob[:nout])  # X[:2N+3], acc (and held flaps' torques)
        v = self._ob_thue[oi].tolist()
        th = v[:3]
        if self._has_stops:
            a0, a1, a2 = self._s_th
            if max(abs(th[0]), abs(th[1]), abs(th[2]), abs(a0), abs(a1), abs(a2)) >= (
                self.pto.theta_stop
            ):
                if X0 is None:
                    X0 = ms.basis.rec @ s0
                self._rk4(X0, b[ns : ns + nf].copy(), b[ns + nf :].copy(), h)
                X1 = self.X
                if not np.isfinite(X1).all():
                    raise FloatingPointError(f"the state diverged at t = {t + dt:.4g} s")
                self.t = t + dt
                self.f_ext = f_ext
                th = X1[6:9].tolist()
                ts = self._theta_stop
                if abs(th[0]) > ts or abs(th[1]) > ts or abs(th[2]) > ts:
                    f = f + self._nonlinear_force(X1)
                self._finish_outputs(X1, f, th, f1, float(e1))
                return
        if not math.isfinite(s1.dot(s1)) and not np.isfinite(s1).all():
            raise FloatingPointError(f"the state diverged at t = {t + dt:.4g} s")
        self._s, self._s_th, self._X = views[k], th, None
        self.t = t + dt
        self.f_ext = f_ext
        # the outputs' tail: PTO torques and powers, eta, end-stop torques
        w0, w1, w2 = v[9:12]
        stop = _NO_STOP
        if self._has_stops:
            ts = self._theta_stop
            if abs(th[0]) > ts or abs(th[1]) > ts or abs(th[2]) > ts:
                stop = stop_torque(th, [w0, w1, w2], self.pto).tolist()
        if self._held:
            t0, t1, t2 = ob[_OB_TAU:_OB_POW].tolist()
            _PACK_TAIL7(self._ob_mem[oi], 8 * _OB_POW, -t0 * w0, -t1 * w1, -t2 * w2,
                        float(e1), *stop)  # fmt: skip
        else:
            (sp0, sp1, sp2), (kp0, kp1, kp2), (bp0, bp1, bp2), (ki0, ki1, ki2) = self._pto_lin
            t0 = sp0 - kp0 * th[0] - bp0 * w0 - ki0 * v[12]
            t1 = sp1 - kp1 * th[1] - bp1 * w1 - ki1 * v[13]
            t2 = sp2 - kp2 * th[2] - bp2 * w2 - ki2 * v[14]
            _PACK_TAIL(self._ob_mem[oi], 8 * _OB_TAU, t0, t1, t2, -t0 * w0, -t1 * w1, -t2 * w2,
                       float(e1), *stop)  # fmt: skip
        self._oi, self._fexc, self._out = oi, f1, None

    def _step_exact1(self, t: float, dt: float, h: float, P: Array, f_ext: Array) -> None:
        """One exact sub-step without convolution: the same operations as the general loop of
        :meth:`step` and :meth:`_update_outputs` (same values to the bit), fewer numpy calls."""
        nx, nf = self.nx, N + 3
        v = self._v
        f, f1, e1 = self._forcing_into(t, h, f_ext, v[nx : nx + N], v[nx + nf : nx + nf + N])
        X0 = self.X
        v[:nx] = X0
        X1 = P @ v
        th = X1[6:9].tolist()
        if self._has_stops:
            lim = self.pto.theta_stop
            a0, a1, a2 = X0[6:9].tolist()
            if max(abs(th[0]), abs(th[1]), abs(th[2]), abs(a0), abs(a1), abs(a2)) >= lim:
                self._rk4(X0, v[nx : nx + nf].copy(), v[nx + nf :].copy(), h)
                X1 = self.X
                th = X1[6:9].tolist()
        if not math.isfinite(np.add.reduce(X1)) and not np.isfinite(X1).all():
            raise FloatingPointError(f"the state diverged at t = {t + dt:.4g} s")
        self.X = X1
        self.t = t + dt
        self.f_ext = f_ext
        # outputs: f = Q0 + set point + F_ext + F_exc(t + h) (+ end stops), as _update_outputs
        if self._has_stops:
            ts = self._theta_stop
            if abs(th[0]) > ts or abs(th[1]) > ts or abs(th[2]) > ts:
                f = f + self._nonlinear_force(X1)
        self._finish_outputs(X1, f, th, f1, float(e1))

    def _finish_outputs(self, X: Array, f: Array, th: list, fexc: Array, eta: float) -> None:
        """The outputs from the state X and the generalised force f."""
        acc = self._a_u @ X + self.minv @ f
        w = X[N + 6 : N + 9].tolist()
        if self._held:  # the reaction torque of the lock
            tau = (self._r_x @ X + self._r_f @ f).tolist()
        else:
            e = X[self.ie].tolist()
            sp, kp, bp, ki = self._pto_lin
            tau = [sp[i] - kp[i] * th[i] - bp[i] * w[i] - ki[i] * e[i] for i in range(3)]
        stop = _NO_STOP
        if self._has_stops:
            ts = self._theta_stop
            if abs(th[0]) > ts or abs(th[1]) > ts or abs(th[2]) > ts:
                stop = stop_torque(th, w, self.pto).tolist()
        self._write_outputs(X, acc, tau, [-tau[i] * w[i] for i in range(3)], eta, fexc, stop)

    def _write_outputs(self, X, acc, tau, power, eta, fexc, stop) -> None:
        """Publish the outputs into the next output buffer, which becomes the current one."""
        oi = 1 - self._oi
        ob = self._obs[oi]
        ob[:_OB_ACC] = X[:_OB_ACC]
        ob[_OB_ACC:_OB_TAU] = acc[:N]
        ob[_OB_TAU:] = [*tau, *power, float(eta), *stop]
        self._oi, self._fexc, self._out = oi, np.asarray(fexc, dtype=float), None

    @property
    def out(self) -> dict:
        """The outputs of the current state: q, u, acc, pto_torque, pto_power,
        wave_elevation, excitation, stop_torque."""
        if self._out is None:
            ob = self._obs[self._oi]
            self._out = {
                "q": ob[:N].copy(),
                "u": ob[N : 2 * N].copy(),
                "acc": ob[_OB_ACC:_OB_TAU].copy(),
                "pto_torque": ob[_OB_TAU:_OB_POW].copy(),
                "pto_power": ob[_OB_POW:_OB_ETA].copy(),
                "wave_elevation": float(ob[_OB_ETA]),
                "excitation": self._fexc,
                "stop_torque": ob[_OB_STOP:].copy(),
            }
        return self._out

    @out.setter
    def out(self, value: dict) -> None:
        X = np.zeros(_OB_ACC)
        X[:N], X[N : 2 * N] = value["q"], value["u"]
        self._write_outputs(X, np.asarray(value["acc"]), value["pto_torque"],
                            value["pto_power"], value["wave_elevation"], value["excitation"],
                            value.get("stop_torque", _NO_STOP))  # fmt: skip
        self._out = value

    # the groups of output_values, in order, and their lengths (an FMU maps each to its
    # variables by the group's name, e.g. hydro_fmu.parameters.OUTPUT_GROUPS)
    OUTPUT_LAYOUT: tuple[tuple[str, int], ...] = (
        ("q", N), ("u", N), ("acc", 6), ("pto_torque", 3), ("pto_power", 3),
        ("wave_elevation", 1), ("stop_torque", 3),
    )  # fmt: skip

    # where the values of OUTPUT_LAYOUT are in :attr:`output_buffer`, in that order
    OUTPUT_INDEX: tuple[int, ...] = (
        *range(2 * N),
        *range(_OB_ACC, _OB_ACC + 6),
        *range(_OB_TAU, _OB_N),
    )

    @property
    def output_buffer(self) -> Array:
        """The current outputs (one of two buffers the steps write in turn; read-only for the
        caller): at :attr:`OUTPUT_INDEX` the values of :attr:`OUTPUT_LAYOUT` (an FMU publishes
        them with one ``take``)."""
        return self._obs[self._oi]

    def output_values(self) -> list[float]:
        """The outputs as floats, group after group of :attr:`OUTPUT_LAYOUT`: q (9), u (9),
        acc[:6], PTO torques (3), PTO powers (3), wave elevation, end-stop torques (3) — without
        building :attr:`out`."""
        return self._obs[self._oi].take(self.OUTPUT_INDEX).tolist()

    def _substeps(self, dt: float) -> tuple[int, float]:
        """(n, dt / n): the fewest equal sub-steps no longer than the internal step (a ratio a
        few ulp above an integer counts as that integer); warns once if dt is longer than the
        internal step and not a multiple of it."""
        r = dt / self.opt.dt
        n = max(1, int(np.ceil(r - 1e-9)))
        if r > 1.0 and abs(r - round(r)) > 1e-6 * r and not self._warned_substeps:
            self._warned_substeps = True
            log.warning(
                "communication step %.6g s is not a multiple of the internal step %.6g s: "
                "%d sub-steps of %.6g s",
                dt,
                self.opt.dt,
                n,
                dt / n,
            )
        return n, dt / n

    def _rk4(self, X0: Array, f0: Array, f1: Array, h: float) -> None:
        m = 1
        if self._has_stops:
            m = max(1, int(np.ceil(h * self._w_stop / 0.5)))
        statics = None
        if self.opt.hydrostatics == "nonlinear" and self.opt.statics_update == "step":
            statics = self._statics  # once per sub-step, chained (rk4_substeps)
        X, chain = rk4_substeps(self._rhs, X0, f0, f1, h, m, statics, self.iq, self._st_chain)
        if statics is not None:
            self._st_chain = chain
        self.X = X

    def _update_outputs(self, f_ext: Array, fexc: Array | None = None, eta: float = 0.0) -> None:
        X = self.X
        if fexc is None:
            fexc, eta = self.exc.at(self.t)
        f = self._const_force(f_ext) + fexc
        if self.morison is not None:
            f = f + self.morison.force(self.t, X[self.iu])
        if self._nonlinear or self._has_stops:
            f = f + self._nonlinear_force(X)
        self._finish_outputs(X, f, X[6:9].tolist(), fexc, eta)

    # -- convenience ------------------------------------------------------------------------------
    def run(
        self, t_end: float, dt: float = 0.02, f_ext: Array | None = None, record_every: int = 1
    ) -> dict[str, Array]:
        """Step from the current time to t_end with a constant external load; record outputs."""
        f_ext = np.zeros(6) if f_ext is None else np.asarray(f_ext, dtype=float)
        n = int(round((t_end - self.t) / dt))
        rec: dict[str, list] = {
            "t": [],
            "q": [],
            "u": [],
            "acc": [],
            "pto_torque": [],
            "pto_power": [],
            "wave_elevation": [],
            "stop_torque": [],
        }
        for k in range(n):
            self.step(self.t, dt, f_ext)
            if (k + 1) % record_every == 0:
                rec["t"].append(self.t)
                for key in list(rec)[1:]:
                    rec[key].append(self.out[key])
        return {k: np.array(v) for k, v in rec.items()}

    def eigenvalues(self) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
        """Eigenvalues and eigenvectors of the linear continuous system (q, u, e, x_r)."""
        return np.linalg.eig(self.A)
