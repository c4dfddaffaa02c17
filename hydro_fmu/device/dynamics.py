"""Time-domain model of any device: the Cummins equation in the device's generalized coordinates.

    (M_q + A_inf,q) du/dt + C_r x_r = Q0 - (C_q + K_pto) q - B_pto u + F_exc(t) + Q_ext + Q_stop
    dx_r/dt = A_r x_r + B_r u,   dq/dt = u

with M_q, C_q, K_pto, B_pto, Q0 (buoyancy + weight at rest; zero for a device in equilibrium,
else the load its moorings or foundations balance) of ``device_model`` (linear, about rest), the
radiation memory fitted as a state-space system to the reduced K(t) = J^T K_b(t) J
(``radiation.fit_radiation``, the fit today's hydro model uses; the pairs it cannot fit are
convolved directly with the tabulated K(t) = (2/pi) int B cos(wt) dw, as WEC-Sim does, the
memory force held over each internal step — RM3's WAMIT data need that; the kernel matched to
A(w) too, today's platform choice, makes RM3 diverge), the excitation
F_exc = J^T X(w) per wave component (``waves``), and the external loads (6-vectors at the
device's load points, global) carried by the load points' Jacobian. The linear part is
stepped exactly (matrix exponential of the first-order-hold augmented system) at the internal
step. The Morison drag of the bodies' drag members (``device.drag``: relative to the
undisturbed wave particle velocity, today's strip code) is evaluated at the start of each
internal step and held over it. PTO end stops (``timedomain.pto.end_stop_force``: the flaps'
buffer d^n (k_s + c_s d') past a stop, never pulling) switch a step that starts or ends past a
stop to RK4 on the whole system, as today's platform model, in sub-steps short beside the
contact's time scales (``_contact_substeps``); with ``quadratic_drag`` (-c u|u| per
coordinate, today's per-DOF drag) every internal step is RK4, the drag at each stage;
``force_convolution``: every pair's memory convolved (``matched_kernel``: today's platform
``radiation = 1``).
A joint held by a PI (``held_by = "pi"``) keeps its coordinate: -kp (q - x_set) - kd u in
K_pto, B_pto and -ki e with de/dt = q - x_set an extra state.

``locked`` coordinates (the device FMU's ``pto_mode`` 1, today's held flaps) stay where they
start, at rest: (M_q + A_inf,q) is inverted over the others only (their rows of the inverse
zero), the coordinate and its radiation memory kept; ``lock_reaction`` is the generalized force
the lock exerts, (M_q + A_inf,q) a - (F - C_q q - C_r x_r) on its row.

``hydrostatics="nonlinear"``: the bodies' buoyancy and weight from their hull meshes at the pose
(``device.hydrostatics``, exact) replace Q0 - C_q q: Q_h(q) = Q0 + Q_mesh(q) - Q_mesh(0) (the
device file's ``hydrostatics_rest = "database"``, default: a mesh whose volume differs from the
database's would else float the body to another draft) or Q_mesh(q) (``"mesh"``: today's
platform FMU), and the free joints' rotations follow the exact Euler-angle rates. Every internal
step is then today's platform RK4 (``timedomain.dynamics``): the linear part with C_q, the
residual d(q) = Q_h(q) - (Q0 - C_q q) ``statics_update = "step"`` evaluated once per RK4
sub-step at its start and continued linearly in time from the previous sub-step's over the
stages (today's ``hydrostatics`` 1), ``"stage"`` exact at every stage (today's 2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hexsim_common.errors import HexsimInputError, check_positive
from hexsim_common.frames import euler_rates_to_omega, skew
from hydro_fmu.device.drag import device_drag
from hydro_fmu.device.hydrostatics import MeshHydrostatics
from hydro_fmu.device.model import DeviceModel
from hydro_fmu.device.reactions import JointReaction
from hydro_fmu.timedomain.integrators import first_order_hold, rk4_substeps
from hydro_fmu.timedomain.pto import end_stop_force
from hydro_fmu.timedomain.radiation import Convolution, fit_radiation
from hydro_fmu.timedomain.reduction import reduce, reduce_stack
from hydro_fmu.timedomain.waves import (
    ExcitationSeries,
    WaveField,
    excitation_coefficients,
    none_waves,
)

Array = NDArray[np.float64]


@dataclass
class PTOChannel:
    """A PTO on coordinate ``index`` (its joint ``name``); ``pi``: the index of its integral
    state among the PI-held joints' (None: a damper/spring PTO)."""

    name: str
    index: int
    damping: float
    stiffness: float
    stops: tuple[float, float] | None
    stop_stiffness: float
    stop_damping: float
    stop_exponent: float
    pi: int | None = None
    integral_gain: float = 0.0
    set_point: float = 0.0


def load_point_map(model: DeviceModel, body: int, point: Array) -> Array:
    """(6, n_q): velocity of ``point`` on device body ``body`` and its angular velocity per
    generalized velocity, at rest."""
    Jb = model.kin.body_map()[6 * body : 6 * body + 6]
    r = np.asarray(point, dtype=float) - model.kin.reference_points[body]
    T = np.eye(6)
    T[0:3, 3:6] = -skew(r)
    return T @ Jb


def _channels(model: DeviceModel) -> list[PTOChannel]:
    out, n_pi = [], 0
    for j in model.device.joints:
        if j.pto is None or j.pto.locked:
            continue
        i = model.kin.joint_coordinates(j.name).start
        pi, ki, sp = None, 0.0, 0.0
        if j.pto.pi:
            pi, ki, sp = n_pi, j.pto.held_gains[1], j.pto.held_position
            n_pi += 1
        p = j.pto
        out.append(
            PTOChannel(
                j.name,
                i,
                model.B_pto[i, i],
                model.K_pto[i, i],
                p.end_stops,
                p.end_stop_stiffness,
                p.end_stop_damping,
                p.end_stop_exponent,
                pi,
                ki,
                sp,
            )  # fmt: skip
        )
    return out


class DeviceDynamics:
    """Stepper of a device in waves (state q, u, e: the PI-held joints' integrals, x_r)."""

    def __init__(
        self,
        model: DeviceModel,
        waves: WaveField | None = None,
        internal_step: float = 0.01,
        radiation=None,
        reactions: Sequence[str] = (),
        hydrostatics: str = "linear",
        locked: Sequence[int] = (),
        drag_ca: float = 0.0,
        quadratic_drag: Sequence[float] | None = None,
        force_convolution: bool = False,
        matched_kernel: bool = False,
        statics_update: str = "step",
    ):
        """``reactions``: the joints whose reaction wrenches to compute (``reaction``);
        ``hydrostatics``: ``"linear"`` (C_q) or ``"nonlinear"`` (the bodies' hull meshes);
        ``locked``: coordinates held where they start, at rest (today's locked flaps: no
        acceleration, (M + A_inf) inverted over the others; the coordinate and its radiation
        memory kept; ``lock_reaction`` the generalized force that holds them); ``drag_ca``:
        the drag members' Morison inertia correction; ``quadratic_drag``: c_k per coordinate,
        -c_k u_k |u_k| at every RK4 stage (any c_k > 0: every step by RK4, as today's platform
        model); ``force_convolution``: the radiation memory by convolution for every pair, K(t)
        as tabulated or, with ``matched_kernel``, matched to the BEM data at the step from the
        passive state-space fit's K(t) (today's platform ``radiation = 1``; a given
        ``radiation`` fit is that prior; RM3's WAMIT data diverge with it);
        ``statics_update``: nonlinear hydrostatics once per RK4 sub-step (``"step"``) or at
        every stage (``"stage"``)."""
        self.model = model
        self.h = check_positive("internal_step", internal_step)
        n = self.n = model.n_q
        if n == 0:
            raise HexsimInputError(
                f"device {model.device.name}", "nothing moves: every joint is fixed or held"
            )
        db, J = model.db, model.J
        self.a_inf = reduce(J, db.added_mass_inf)
        minf = self.minf = model.M + self.a_inf
        self.minv = np.linalg.inv(minf)
        self.locked = np.array(sorted(set(locked)), dtype=np.intp)
        if self.locked.size:
            free = np.setdiff1d(np.arange(n), self.locked)
            self.minv = np.zeros((n, n))
            self.minv[np.ix_(free, free)] = np.linalg.inv(minf[np.ix_(free, free)])
        if radiation is not None and force_convolution:
            # a given state-space fit is the matched kernel's prior (as fitting afresh makes it)
            conv_data = (db.omega, reduce(J, db.radiation_damping), reduce(J, db.added_mass),
                         self.a_inf)  # fmt: skip
            given = radiation.convolved(db.irf_time, reduce_stack(J, db.irf), conv_data)
            if not matched_kernel or given is None:
                raise HexsimInputError(
                    "radiation", "a given fit and force_convolution need the matched kernel "
                    "and a passive state-space fit of every pair"
                )  # fmt: skip
            radiation = given
        if radiation is None:
            radiation = fit_radiation(
                db.irf_time,
                reduce_stack(J, db.irf),
                db.omega,
                reduce(J, db.radiation_damping),
                reduce(J, db.added_mass),
                self.a_inf,
                np.diag(minf),
                force_convolution=force_convolution,
            )
        self.rad = radiation
        self._matched = force_convolution and matched_kernel
        self._has_conv = radiation.has_convolution
        self.hydrostatics = None  # MeshHydrostatics when nonlinear
        if hydrostatics == "nonlinear":
            if reactions:
                raise HexsimInputError(
                    "reactions", "joint reactions are linear only: not with nonlinear hydrostatics"
                )
            if statics_update not in ("step", "stage"):
                raise HexsimInputError("statics_update", f"step or stage, got {statics_update!r}")
            self.hydrostatics = MeshHydrostatics(model)
            rest = np.zeros(n) if model.static_force is None else model.static_force
            # Q_h(q) = Q_mesh(q) + offset: the database's rest balance, or the meshes' own
            self._mesh_offset = np.zeros(n)
            if model.device.hydrostatics_rest == "database":
                self._mesh_offset = rest - self.hydrostatics.generalized_force(np.zeros(n))
            self._static_rest = rest
        elif hydrostatics != "linear":
            raise HexsimInputError("hydrostatics", f'"linear" or "nonlinear", got {hydrostatics!r}')
        self.statics_update = statics_update
        self._res_last: tuple[Array, Array] | None = None  # (q, d(q)) of the last evaluation
        # (q at the end of the last RK4 sub-step, its length, d at its start)
        self._st_chain: tuple[Array, float, Array] | None = None
        # the free joints' rotation coordinates (Euler angles: exact rates when nonlinear)
        kin = model.kin
        self._euler = [c.start + 3 for k, c in zip(kin.order, kin.coords, strict=True)
                       if model.device.joints[k].type == "free"]  # fmt: skip
        self._conv: dict[float, object] = {}  # Convolution per internal step length
        self.ptos = _channels(model)
        pis = [p for p in self.ptos if p.pi is not None]
        npi, nr = len(pis), radiation.n_states
        self.nx = 2 * n + npi + nr
        self.nf = n + npi  # forcing: generalized force, PI set points
        self.iq, self.iu = slice(0, n), slice(n, 2 * n)
        self.ie, self.ir = slice(2 * n, 2 * n + npi), slice(2 * n + npi, self.nx)
        self.stiffness = stiffness = model.C  # the restoring of the linear part (no PTO)
        A = np.zeros((self.nx, self.nx))
        A[self.iq, self.iu] = np.eye(n)
        A[self.iu, self.iq] = -self.minv @ (stiffness + model.K_pto)
        A[self.iu, self.iu] = -self.minv @ model.B_pto
        A[self.iu, self.ir] = -self.minv @ radiation.c
        A[self.ir, self.ir] = radiation.a
        A[self.ir, self.iu] = radiation.b
        B = np.zeros((self.nx, self.nf))
        B[self.iu, :n] = self.minv
        self.set_points = np.array([p.set_point for p in pis])
        f_set = np.zeros(n)  # kp x_set of each PI: -kp (q - x_set)
        for k, p in enumerate(pis):
            A[2 * n + k, p.index] = 1.0  # de/dt = q - x_set
            A[self.iu, 2 * n + k] = -self.minv[:, p.index] * p.integral_gain
            B[2 * n + k, n + k] = -1.0
            f_set[p.index] = p.stiffness * p.set_point
        self.A, self.B = A, B
        self._a_u = np.ascontiguousarray(A[self.iu])
        self._disc: dict[float, Array] = {}
        self._stops = [p for p in self.ptos if p.stops is not None]
        self._stop_index = np.array([p.index for p in self._stops], dtype=np.intp)
        self._stop_lo = [p.stops[0] for p in self._stops]
        self._stop_hi = [p.stops[1] for p in self._stops]
        self._v = np.zeros(self.nx + 2 * n)  # [X | f0 | f1] of the exact step
        # RK4 in contact: the linear part's fastest rate (its stability) and 1 / I_eff per DOF
        rk4 = self._stops or self.hydrostatics is not None
        self._rate_linear = float(np.abs(np.linalg.eigvals(A)).max()) if rk4 else 0.0
        self._inv_inertia = np.diag(self.minv).copy()
        dev = model.device
        self.load_maps = {
            lp.name: load_point_map(model, dev.body_index(lp.body), lp.point)
            for lp in dev.load_points
        }
        self.body_maps = model.kin.body_map()
        self.drag = device_drag(model, check_positive("drag_ca", drag_ca, allow_zero=True))
        quad = np.zeros(n) if quadratic_drag is None else np.asarray(quadratic_drag, float)
        if quad.shape != (n,) or not np.all(np.isfinite(quad)) or np.any(quad < 0):
            raise HexsimInputError("quadratic_drag", f"{n} values >= 0, got {quadratic_drag!r}")
        self.quadratic_drag = quad if np.any(quad > 0) else None
        # RK4 sub-steps out of contact (quadratic drag): h r / m <= 0.5 for the stops' linear
        # frequency sqrt((k_s + K_pto) / (M + A_inf)_ii), as today's platform model
        r = [np.sqrt((p.stop_stiffness + max(p.stiffness, 0.0)) / minf[p.index, p.index])
             for p in self.ptos if p.stops is not None and p.index not in self.locked]  # fmt: skip
        self._rate_stops = float(max(r, default=0.0))
        q0 = np.zeros(n) if model.static_force is None else model.static_force
        self.q0 = q0 + f_set
        self.X = np.zeros(self.nx)
        self.acc = np.zeros(n)  # generalized acceleration at self.t
        self.track_acceleration = bool(self.locked.size)  # keep acc current (and reactions)
        self.force_now = np.zeros(n)  # the generalized force besides the linear terms, with acc
        self.h_used = self.h  # the internal step of the last communication step
        self.reactions: dict[str, JointReaction] = {}
        self._loads: dict | None = None  # the external loads of the last step
        self.t = 0.0
        self.eta = 0.0  # wave elevation at the origin at self.t
        self._f_last: tuple[float, Array] | None = None  # (t, F_exc(t)) of the last step's end
        self.waves = waves or none_waves()
        self.reactions = {name: JointReaction(self, name) for name in reactions}
        self.set_waves(self.waves)

    @property
    def q(self) -> Array:
        return self.X[self.iq]

    @property
    def u(self) -> Array:
        return self.X[self.iu]

    def stable(self) -> bool:
        return bool(np.max(np.linalg.eigvals(self.A).real) < 1e-7)

    def set_waves(self, waves: WaveField) -> None:
        db, J = self.model.db, self.model.J
        exc_q = np.einsum("wbk,kj->wbj", db.excitation, J)
        self.waves = waves
        self._f_last = None
        self.exc = ExcitationSeries(
            waves, excitation_coefficients(waves, db.omega, db.headings, exc_q)
        )
        if self.drag is not None:
            self.drag.set_waves(waves.omega, waves.amplitude, waves.heading, waves.ramp)
        for r in self.reactions.values():
            r.set_waves(waves)

    def memory_force(self) -> Array:
        """The radiation memory force on the coordinates at the current state (C_r x_r plus
        the convolved pairs' at the newest velocity)."""
        f = self.rad.c @ self.X[self.ir]
        conv = self._conv.get(round(self.h_used, 12)) if self._conv else None
        if conv is not None:
            f = f + conv.force()
        return f

    def reaction(self, joint: str) -> Array:
        """(6,) the wrench joint ``joint`` transmits to its child's subtree at the current state
        (F, M about the joint point, global; one of the ``reactions`` given)."""
        return self.reactions[joint].wrench(self, self._loads)

    def _discrete(self, h: float) -> tuple[Array, Array]:
        """([Phi | G0 | G1], constant part) of the exact first-order-hold step of length h
        (cached per h)."""
        key = round(h, 12)
        if key not in self._disc:
            nx, nf, n = self.nx, self.nf, self.n
            P = first_order_hold(self.A, self.B, h)
            phi, g0, g1 = P[:, :nx], P[:, nx : nx + nf], P[:, nx + nf :]
            # the constant part of the step: the PI set points (both ends)
            sp = np.r_[np.zeros(n), self.set_points]
            x_const = g0 @ sp + g1 @ sp
            self._disc[key] = (
                np.ascontiguousarray(np.hstack([phi, g0[:, :n], g1[:, :n]])),
                x_const,
            )
        return self._disc[key]

    def _convolution(self, h: float):
        """The direct convolution of the pairs the fit left to it, at step h (None if none)."""
        if not self._has_conv:
            return None
        key = round(h, 12)
        if key not in self._conv:
            if self._conv:
                raise HexsimInputError(
                    "step", "the radiation convolution needs one internal step length throughout"
                )
            # K(t) as tabulated (WEC-Sim's), or today's platform kernel matched to the BEM data
            # at the step (all pairs convolved, matched_kernel)
            self._conv[key] = (
                self.rad.convolution(h)
                if self._matched
                else Convolution(self.rad.conv_time, self.rad.conv_kernel, h)
            )
        return self._conv[key]

    def stop_force(self, X: Array | None = None) -> Array:
        """Generalized end-stop forces at the current state (or X; only push back)."""
        X = self.X if X is None else X
        f = np.zeros(self.n)
        for p in self._stops:
            i = p.index
            f[i] = end_stop_force(
                X[i], X[self.n + i], *p.stops, p.stop_stiffness, p.stop_damping, p.stop_exponent
            )
        return f

    def in_contact(self) -> bool:
        """Is a PTO past one of its end stops at the current state?"""
        return self._in_contact(self.X)

    def _in_contact(self, X: Array) -> bool:
        if not self._stops:
            return False
        x = X[self._stop_index].tolist()
        bounds = zip(x, self._stop_lo, self._stop_hi, strict=True)
        return any(not lo <= v <= hi for v, lo, hi in bounds)

    def hydrostatic_residual(self, q: Array | None = None) -> Array:
        """Nonlinear hydrostatics: d(q) = Q_h(q) - (Q0 - C_q q), the part the linear model does
        not carry (zeros when linear; the last evaluation reused at the same q)."""
        if self.hydrostatics is None:
            return np.zeros(self.n)
        q = self.q if q is None else q
        last = self._res_last
        if last is not None and np.array_equal(last[0], q):
            return last[1]
        d = self.hydrostatics.generalized_force(q) + self._mesh_offset
        d -= self._static_rest - self.stiffness @ q
        self._res_last = (np.array(q, dtype=float), d)
        return d

    def drag_force(self) -> Array:
        """Generalized Morison drag of the drag members at the current time and velocity
        (``device.drag``: relative to the undisturbed wave particle velocity)."""
        return np.zeros(self.n) if self.drag is None else self.drag.force(self.t, self.u)

    def quadratic_drag_force(self, u: Array | None = None) -> Array:
        """c_k u_k |u_k| per coordinate at velocity u (default the current; the drag is its
        negative; ``quadratic_drag``)."""
        u = self.u if u is None else u
        return self.quadratic_drag * u * np.abs(u)

    def external_force(self, loads: dict[str, Array] | None) -> Array:
        """Q_ext = sum over load points of J_p^T (F, M) (global, about the point)."""
        f = np.zeros(self.n)
        for name, w in (loads or {}).items():
            f += self.load_maps[name].T @ np.asarray(w, dtype=float)
        return f

    def _rate(self, X: Array, f: Array) -> Array:
        """dX/dt at state X with the generalized force f (the end stops at X added)."""
        dx = self.A @ X
        if self.quadratic_drag is not None:
            f = f - self.quadratic_drag_force(X[self.iu])
        dx[self.iu] += self.minv @ (f + self.stop_force(X))
        dx[self.ie] -= self.set_points
        return dx

    def _rate_nonlinear(self, X: Array, f: Array, statics: Array | None) -> Array:
        """``_rate`` with the nonlinear hydrostatics' residual ``statics`` (None: at X) and the
        free joints' Euler-angle rates."""
        if statics is None:
            statics = self.hydrostatic_residual(X[self.iq])
        dx = self._rate(X, f + statics)
        n = self.n
        for i in self._euler:
            e = euler_rates_to_omega(*X[i : i + 3])
            dx[i : i + 3] = np.linalg.solve(e, X[n + i : n + i + 3])
        return dx

    def _contact_substeps(self, h: float, X0: Array, X1: Array) -> int:
        """RK4 sub-steps of a step h in contact: h r / m <= 0.25 for the contact's tangent
        frequency r = sqrt(k_t / I_eff) and rate c_t / I_eff (k_t = dF/dd = n d^(n-1)
        (k_s + c_s d') + K_pto, c_t = c_s d^n at the larger penetration d and rate of X0 and of
        X1, the step without the stops: they only slow the entry), h r / m <= 2 for the linear
        part's fastest eigenvalue (RK4's stability)."""
        n, rate = self.n, self._rate_linear / 8.0
        for p in self._stops:
            i = p.index
            lo, hi = p.stops
            d = max(lo - X0[i], X0[i] - hi, lo - X1[i], X1[i] - hi, 0.0)
            v = max(abs(X0[n + i]), abs(X1[n + i]))
            k = max(p.stiffness, 0.0)
            if d > 0.0:
                k += (
                    p.stop_exponent
                    * d ** (p.stop_exponent - 1)
                    * (p.stop_stiffness + p.stop_damping * v)
                )
            c = p.stop_damping * d**p.stop_exponent
            inv = self._inv_inertia[i]
            rate = max(rate, np.sqrt(k * inv), c * inv)
        return max(1, int(np.ceil(h * rate / 0.25)))

    def _advance_in_contact(self, X: Array, h: float, f0: Array, f1: Array, m: int) -> Array:
        """The step h from X in m classical RK4 sub-steps of the whole system with the end stops
        (forcing f0 -> f1 linear in time; nonlinear hydrostatics: ``_advance_nonlinear``)."""
        if self.hydrostatics is not None:
            return self._advance_nonlinear(X, h, f0, f1, m)
        return rk4_substeps(lambda x, f, _: self._rate(x, f), X, f0, f1, h, m)[0]

    def _advance_nonlinear(self, X: Array, h: float, f0: Array, f1: Array, m: int) -> Array:
        """``_advance_in_contact`` with the nonlinear hydrostatics as today's platform
        (``statics_update``, the module's docstring: today's ``HydroDynamics._rk4``)."""
        statics = self.hydrostatic_residual if self.statics_update == "step" else None
        X, chain = rk4_substeps(self._rate_nonlinear, X, f0, f1, h, m, statics, self.iq,
                                self._st_chain)  # fmt: skip
        if statics is not None:
            self._st_chain = chain
        return X

    def step(self, t: float, dt: float, loads: dict[str, Array] | None = None) -> None:
        """Advance from t to t + dt (external loads held over the step)."""
        if dt <= 0:
            raise HexsimInputError("step", f"communication step must be > 0, got {dt}")
        k = max(1, int(np.ceil(dt / self.h - 1e-9)))
        h = self.h_used = dt / k
        f_ext = self.external_force(loads) + self.q0
        conv = self._convolution(h)
        last = self._f_last
        f0 = last[1] if last is not None and last[0] == t else self.exc.at(t)[0]
        eta = 0.0
        d, x_const = self._discrete(h)
        v, nx, n = self._v, self.nx, self.n
        v0, v1 = v[nx : nx + n], v[nx + n :]  # the forcing at the sub-step's ends
        has_const = bool(self.set_points.size)
        c0 = self._in_contact(self.X)
        # RK4 every step (quadratic drag, nonlinear hydrostatics): sub-steps as today's platform
        # (h r / m <= 0.5 for the stops), and h r / m <= 2 for the fastest linear eigenvalue
        quad = self.quadratic_drag is not None or self.hydrostatics is not None
        m_quad = max(1, math.ceil(h * self._rate_stops / 0.5), math.ceil(h * self._rate_linear / 2))
        for i in range(k):
            ti = t + i * h
            z = self.exc.phasor_at(ti)  # exp(-i w t_i) of the excitation: the drag's too
            f1, eta = self.exc.at_next(ti, h)
            extra = f_ext
            if self.drag is not None:  # at the step's start, held over it
                extra = extra + self.drag.force(ti, self.u, z)
            if conv is not None:
                extra = extra - conv.force()
            X0 = self.X
            v[:nx] = X0
            np.add(f0, extra, out=v0)
            np.add(f1, extra, out=v1)
            X1 = d @ v  # the exact first-order-hold step (_advance)
            if has_const:
                X1 += x_const
            c1 = self._in_contact(X1)
            if c0 or c1:
                m = self._contact_substeps(h, X0, X1)
                if quad:
                    m = max(m, m_quad)
                X1 = self._advance_in_contact(X0, h, f0 + extra, f1 + extra, m)
                c1 = self._in_contact(X1)
            elif quad:
                X1 = self._advance_in_contact(X0, h, f0 + extra, f1 + extra, m_quad)
                c1 = self._in_contact(X1)
            self.X, c0 = X1, c1
            if conv is not None:
                conv.push(self.u)
            for r in self.reactions.values():
                r.push(self.u)
            f0 = f1
        if not np.isfinite(self.X).all():
            raise FloatingPointError(f"the device state diverged at t = {t + dt:.4g} s")
        self.t = t + dt
        self._f_last = (self.t, f0)
        self.eta = eta
        self._loads = loads
        if quad or conv is not None:  # at t + dt with the drag, statics, memory of the end state
            if self.reactions or self.track_acceleration:  # (today's RK4 and convolution)
                self.update_acceleration(loads)
        elif self.reactions or self.track_acceleration:  # at t + dt (the last sub-step's forcing)
            f = self.force_now = f0 + extra + (self.stop_force() if self._stops else 0.0)
            self.acc = self._a_u @ self.X + self.minv @ f

    def update_acceleration(self, loads: dict[str, Array] | None = None) -> Array:
        """Set :attr:`acc` to the generalized acceleration at the current time and state with
        the external ``loads`` (as a step ends: the drag and residual statics at the state)."""
        f = self.exc.at(self.t)[0] + self.external_force(loads) + self.q0 + self.drag_force()
        if self.hydrostatics is not None:
            f = f + self.hydrostatic_residual()
        if self._stops:
            f = f + self.stop_force()
        if self.quadratic_drag is not None:
            f = f - self.quadratic_drag_force()
        conv = self._conv.get(round(self.h_used, 12)) if self._conv else None
        if conv is not None:
            f = f - conv.force()
        self.force_now = f
        self.acc = self._a_u @ self.X + self.minv @ f
        return self.acc

    def lock_reaction(self) -> Array:
        """The generalized force holding each ``locked`` coordinate at the current state:
        (M + A_inf) acc - (F - C q - C_r x_r) on its row, F the force of the step's end (today's
        held-flap torque)."""
        L = self.locked
        memory = self.rad.c[L] @ self.X[self.ir]
        rest = self.force_now[L] - self.stiffness[L] @ self.q - memory
        return self.minf[L] @ self.acc - rest

    # -- outputs ------------------------------------------------------------------------------
    def body_motion(self) -> Array:
        """(nb, 6) each body's small displacement (reference point, rotation vector)."""
        return (self.body_maps @ self.q).reshape(-1, 6)

    def body_velocity(self) -> Array:
        return (self.body_maps @ self.u).reshape(-1, 6)

    def pto_own_force(self) -> Array:
        """The PTOs' own force/torque on their coordinates (damper + spring, or the PI's
        -kp (q - x_set) - ki int - kd u), end stops excluded."""
        q, u, X, n = self.q, self.u, self.X, self.n
        return np.array(
            [
                -p.damping * u[p.index]
                - p.stiffness * (q[p.index] - p.set_point)
                - (0.0 if p.pi is None else p.integral_gain * X[2 * n + p.pi])
                for p in self.ptos
            ]
        )

    def pto_force(self) -> Array:
        """Force/torque of each PTO on its coordinate (its own, end stops included)."""
        fs = self.stop_force()
        return self.pto_own_force() + np.array([fs[p.index] for p in self.ptos])

    def pto_power(self) -> Array:
        """Absorbed power of each PTO (its own force, stops excluded: -F v)."""
        u = self.u
        return -self.pto_own_force() * np.array([u[p.index] for p in self.ptos])

    def get_state(self) -> dict:
        conv = {k: c.get_state() for k, c in self._conv.items()}
        reac = {k: (r.hist.copy(), self.acc.copy()) for k, r in self.reactions.items()}
        return {
            "X": self.X.copy(), "t": self.t, "exc": self.exc.get_state(), "conv": conv,
            "reactions": reac, "loads": self._loads, "statics": self._st_chain,
        }  # fmt: skip

    def set_state(self, state: dict) -> None:
        self.X = state["X"].copy()
        self.t = state["t"]
        self._f_last = None
        self.exc.set_state(state["exc"])
        for k, hist in state.get("conv", {}).items():
            self._conv[k].set_state(hist)
        for k, (hist, acc) in state.get("reactions", {}).items():
            self.reactions[k].hist[:] = hist
            self.acc = acc.copy()
        self._loads = state.get("loads")
        self._st_chain = state.get("statics")
