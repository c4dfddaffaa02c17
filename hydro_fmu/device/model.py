"""A device over its hydro database, in generalized coordinates; its frequency-domain solution.

Body DOFs (6 per database body, about each body's reference point) reach the generalized
coordinates q through J = S J_dev (``device_kinematics.body_map``; S places the device bodies
among the database's, whose other bodies stay fixed). In q:

    M_q = J^T M J,  A_q(w) = J^T A(w) J,  B_q(w) = J^T B(w) J,  F_q(w, beta) = J^T X(w, beta),
    C_q = J^T C_b J + C_geo + K_pto

with C_b each body's restoring about its reference point: the database's (buoyancy + the
weight of rho V at the database's cog), corrected to the body's own mass and cog on the rotation
block (-m g (z_G - z_r) on roll and pitch, m g (x_G - x_r), m g (y_G - y_r) on roll-yaw and
pitch-yaw, as capytaine writes them); C_geo = -d^2/dq^2 sum_b f_b . r_b(q), the change of
direction of the net static force f_b = (rho g V_b - m_b g) z at the reference point when the
joints turn it (zero for free bodies in equilibrium; for a buoyant flap on a hinge it is the
buoyancy-minus-weight moment arm); the net static moments' second-order terms are not included.

Frequency domain (capytaine's exp(-i w t), x(t) = Re(X e^{-i w t}) per unit wave amplitude):

    [-w^2 (M_q + A_q) - i w (B_q + B_pto) + C_q] X = F_q,

written and solved here independently of the time-domain code (``response``). Natural periods:
undamped eigen-analysis with A(w) iterated to w = w_n (``natural_periods``).
A database that carries an exact ``generalized_stiffness`` for these coordinates (ours, from the
nonlinear hydrostatics, hinge reactions included) gives C_q directly (its rows and columns of
the held joints, locked at 0, removed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hexsim_common.frames import skew as _skew
from hydro_fmu.bem.postpro import rigid_mass_matrix
from hydro_fmu.database import HydroDatabase
from hydro_fmu.device.database import (
    database_body_names,
    gravity_cogs,
    read_bemio_database,
    read_capytaine_database,
)
from hydro_fmu.device.file import Device, load_device
from hydro_fmu.device.kinematics import DeviceKinematics, device_kinematics
from hydro_fmu.timedomain.pto import optimal_damping

Array = NDArray[np.float64]
Z = np.array([0.0, 0.0, 1.0])


def load_database(device: Device) -> HydroDatabase:
    """The device's hydro database (all its bodies), whatever its format."""
    if device.database_format == "wamit":
        from hydro_fmu.io.wamit import read_wamit_out

        return read_wamit_out(device.database_file, rho=device.rho)
    if device.database_format == "capytaine":
        from hydro_fmu.io.bemio import read_capytaine_netcdf

        ds = read_capytaine_netcdf(device.database_file)
        names = []
        for d in ds["radiating_dof"].values:
            b = str(d).split("__")[0]
            if b not in names:
                names.append(b)
        refs = {}
        for i, b in enumerate(names):
            body = next((x for x in device.bodies if x.database_body in (b, i + 1)), None)
            if body is not None and body.reference_point is not None:
                refs[b] = body.reference_point
        return read_capytaine_database(device.database_file, refs)
    return read_bemio_database(device.database_file)


def gravity_stiffness(mass: float, cog: Array, ref: Array, g: float) -> Array:
    """6x6 restoring of a weight m g at ``cog`` for rotations about ``ref`` (capytaine's terms)."""
    d = np.asarray(cog, dtype=float) - np.asarray(ref, dtype=float)
    k = np.zeros((6, 6))
    k[3, 3] = k[4, 4] = -mass * g * d[2]
    k[3, 5] = mass * g * d[0]
    k[4, 5] = mass * g * d[1]
    return k


@dataclass
class DeviceModel:
    """A device in generalized coordinates over its database (linear, at rest)."""

    device: Device
    db: HydroDatabase
    kin: DeviceKinematics
    db_index: list[int | None]  # database body of each device body (None: no hydrodynamics)
    masses: Array  # (nb,) kg
    J: Array  # (6 N_db, n_q)
    M: Array  # (n_q, n_q)
    C: Array  # restoring (without PTO)
    K_pto: Array
    B_pto: Array
    static_force: Array | None = None  # (n_q,) Q0 = J^T (buoyancy at cb + weight at cog)
    body_stiffness: Array | None = None  # (6 N_db, 6 N_db) C_b, corrected to the real masses
    body_mass: Array | None = None  # (6 nb, 6 nb) device bodies' mass matrices
    net_up: Array | None = None  # (nb,) rho g V - m g [N] of each device body
    Ki_pto: Array | None = None  # (n_q, n_q) integral gains of the PI-held joints (diagonal)

    @property
    def n_q(self) -> int:
        return self.kin.n_q

    @property
    def coordinate_names(self) -> list[str]:
        return self.kin.coordinate_names

    def coordinate(self, name: str) -> int:
        return self.coordinate_names.index(name)

    def _interp(self, arr: Array, omega: float) -> Array:
        w = self.db.omega
        if not w[0] - 1e-9 <= omega <= w[-1] + 1e-9:
            raise HexsimInputError(
                "omega", f"{omega:.4g} rad/s is outside the database's {w[0]:.4g}..{w[-1]:.4g}"
            )
        i = int(np.clip(np.searchsorted(w, omega) - 1, 0, len(w) - 2))
        f = (omega - w[i]) / (w[i + 1] - w[i])
        return (1 - f) * arr[i] + f * arr[i + 1]

    def added_mass(self, omega: float) -> Array:
        return self.J.T @ self._interp(self.db.added_mass, omega) @ self.J

    def damping(self, omega: float) -> Array:
        return self.J.T @ self._interp(self.db.radiation_damping, omega) @ self.J

    def excitation(self, omega: float, heading: float = 0.0) -> NDArray[np.complex128]:
        x = self.db.excitation_at(heading)
        return self.J.T @ self._interp(x, omega)

    def response(self, omega: float, heading: float = 0.0) -> NDArray[np.complex128]:
        """Complex amplitudes of q per unit wave amplitude (exp(-i w t))."""
        z = (
            -(omega**2) * (self.M + self.added_mass(omega))
            - 1j * omega * (self.damping(omega) + self.B_pto)
            + self.C
            + self.K_pto
        )
        if self.Ki_pto is not None:  # -ki int q dt = -ki q / (-i w)
            z = z + 1j * self.Ki_pto / omega
        return np.linalg.solve(z, self.excitation(omega, heading))

    def joint_reaction(
        self, joint: str, omega: float, heading: float = 0.0
    ) -> NDArray[np.complex128]:
        """Complex amplitude (per unit wave amplitude) of the wrench (F, M about the joint point,
        global) that ``joint`` transmits from its parent to the child's subtree: the sum over
        the subtree of M a - F (inertia minus hydrodynamic, restoring and static-force-turning
        loads), so its moment about a revolute axis is the PTO torque. Linear, dynamic part."""
        dev = self.device
        k = next((i for i, j in enumerate(dev.joints) if j.name == joint), None)
        if k is None:
            raise HexsimInputError("joint", f"{joint!r} is not a joint of {dev.name}")
        j = dev.joints[k]
        p = j.point if j.point is not None else self.kin.reference_points[dev.body_index(j.child)]
        x = self.response(omega, heading)
        xi = self.J @ x  # database body DOFs
        xi_dev = self.kin.body_map() @ x
        a = self._interp(self.db.added_mass, omega)
        b = self._interp(self.db.radiation_damping, omega)
        f_hyd = (
            self._interp(self.db.excitation_at(heading), omega)
            + (omega**2 * a + 1j * omega * b) @ xi
            - self.body_stiffness @ xi
        )
        out = np.zeros(6, dtype=complex)
        for i in self._subtree(j.child):
            rows = slice(6 * i, 6 * i + 6)
            w = -(omega**2) * self.body_mass[rows, rows] @ xi_dev[rows]
            kdb = self.db_index[i]
            if kdb is not None:
                w = w - f_hyd[6 * kdb : 6 * kdb + 6]
            else:  # a body without hydrodynamics: its weight's restoring only
                g6 = gravity_stiffness(
                    self.masses[i], dev.bodies[i].cog, self.kin.reference_points[i], self.db.g
                )
                w = w + g6 @ xi_dev[rows]
            r = self.kin.reference_points[i] - p
            t = np.eye(6, dtype=complex)
            t[3:6, 0:3] = _skew(r)
            w = t @ w
            # the net static force (rho g V - m g) z at the moved reference point
            w[3:6] -= np.cross(xi_dev[6 * i : 6 * i + 3], [0.0, 0.0, self.net_up[i]])
            out += w
        return out

    def _subtree(self, body: str) -> list[int]:
        dev = self.device
        parent = {jt.child: jt.parent for jt in dev.joints}
        out = []
        for i, b in enumerate(dev.bodies):
            cur = b.name
            while cur != body and cur in parent:
                cur = parent[cur]
            if cur == body:
                out.append(i)
        return out

    def natural_periods(self, iterations: int = 100) -> Array:
        """Undamped natural periods [s] of the n_q modes, sorted, A(w) taken at each mode's own
        w_n (clipped to the database's range); np.inf for modes without restoring."""
        k = self.C + self.K_pto

        def eig(a: Array) -> Array:
            return np.sort(np.linalg.eigvals(np.linalg.solve(self.M + a, k)).real)

        lam0 = eig(self.J.T @ self.db.added_mass_inf @ self.J)
        scale = max(float(np.abs(lam0).max()), 1e-30)
        w_lo, w_hi = self.db.omega[0], self.db.omega[-1]
        out = []
        for m, lam in enumerate(lam0):
            if lam <= 1e-9 * scale:
                out.append(np.inf)
                continue
            w = np.sqrt(lam)
            for _ in range(iterations):
                w_new = np.sqrt(max(eig(self.added_mass(float(np.clip(w, w_lo, w_hi))))[m], 0.0))
                done = abs(w_new - w) < 1e-10 * w
                w = w_new
                if done:
                    break
            out.append(2 * np.pi / w if w > 0 else np.inf)
        return np.array(out)[::-1]

    def damped_modes(self, iterations: int = 100) -> tuple[Array, Array]:
        """(periods [s], damping ratios) of the oscillating modes with radiation and PTO damping:
        the eigenvalues s = -zeta |s| + i w_d of the first-order system of
        (M + A(w)) x'' + (B(w) + B_pto) x' + (C + K_pto) x = 0, A and B at each mode's own w_d
        (iterated from the undamped w_n)."""
        k = self.C + self.K_pto
        n = self.n_q
        w_lo, w_hi = self.db.omega[0], self.db.omega[-1]

        def eig(w: float) -> NDArray[np.complex128]:
            wc = float(np.clip(w, w_lo, w_hi))
            minv = np.linalg.inv(self.M + self.added_mass(wc))
            a = np.zeros((2 * n, 2 * n))
            a[:n, n:] = np.eye(n)
            a[n:, :n] = -minv @ k
            a[n:, n:] = -minv @ (self.damping(wc) + self.B_pto)
            return np.linalg.eigvals(a)

        periods, zetas = [], []
        for t_n in self.natural_periods():
            if not np.isfinite(t_n):
                continue
            w = 2 * np.pi / t_n
            lam = None
            for _ in range(iterations):
                ev = eig(w)
                ev = ev[ev.imag > 0]
                if len(ev) == 0:
                    break
                lam = ev[np.argmin(np.abs(ev.imag - w))]
                done = abs(lam.imag - w) < 1e-10 * w
                w = float(lam.imag)
                if done:
                    break
            if lam is not None:
                periods.append(2 * np.pi / lam.imag)
                zetas.append(-lam.real / abs(lam))
        return np.array(periods), np.array(zetas)


def _db_index(device: Device, names: list[str], c: list) -> list[int | None]:
    out: list[int | None] = []
    for b in device.bodies:
        d = b.database_body
        if d is None:
            out.append(None)
        elif isinstance(d, int):
            if d > len(names):
                c.append(
                    HexsimInputError(
                        f"body {b.name}.database_body",
                        f"{d} but the database has {len(names)} bodies",
                    )
                )
                out.append(None)
            else:
                out.append(d - 1)
        elif d in names:
            out.append(names.index(d))
        else:
            c.append(
                HexsimInputError(
                    f"body {b.name}.database_body",
                    f"{d!r} is not one of the database's bodies {names}",
                )
            )
            out.append(None)
    used = [i for i in out if i is not None]
    for i in {i for i in used if used.count(i) > 1}:
        c.append(HexsimInputError("bodies", f"database body {names[i]} used twice"))
    return out


def build_device_model(device: Device | str, db: HydroDatabase | None = None) -> DeviceModel:
    """Assemble the linear device model (loads the database unless given)."""
    dev = load_device(device) if isinstance(device, str) else device
    db = load_database(dev) if db is None else db
    names = database_body_names(db)
    errors: list[HexsimInputError] = []
    idx = _db_index(dev, names, errors)
    nb = len(dev.bodies)
    refs = np.zeros((nb, 3))
    masses = np.zeros(nb)
    vols = np.zeros(nb)
    for i, b in enumerate(dev.bodies):
        k = idx[i]
        if k is not None:
            refs[i] = db.reference_points[k]
            vols[i] = db.displaced_volumes[k] if len(db.displaced_volumes) > k else 0.0
            if b.reference_point is not None and np.linalg.norm(b.reference_point - refs[i]) > 1e-6:
                errors.append(
                    HexsimInputError(
                        f"body {b.name}.reference_point",
                        f"{b.reference_point.tolist()} but the database's is {refs[i].tolist()}",
                    )
                )
        else:
            refs[i] = b.reference_point if b.reference_point is not None else b.cog
        if b.mass == "equilibrium":
            if vols[i] <= 0:
                errors.append(
                    HexsimInputError(
                        f"body {b.name}.mass",
                        '"equilibrium" needs the displaced volume; the database has none',
                    )
                )
            masses[i] = db.rho * vols[i]
        else:
            masses[i] = float(b.mass)
    if errors:
        raise HexsimInputErrors(errors, context=f"device {dev.name}")
    kin = device_kinematics(dev, refs)
    J_dev = kin.body_map()
    n_db = len(names)
    J = np.zeros((6 * n_db, kin.n_q))
    for i, k in enumerate(idx):
        if k is not None:
            J[6 * k : 6 * k + 6] = J_dev[6 * i : 6 * i + 6]
    m_dev = np.zeros((6 * nb, 6 * nb))
    for i, b in enumerate(dev.bodies):
        d = b.cog - refs[i]
        inertia_ref = b.inertia + masses[i] * (d @ d * np.eye(3) - np.outer(d, d))
        m_dev[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = rigid_mass_matrix(
            masses[i], b.cog, inertia_ref, refs[i]
        )
    M = J_dev.T @ m_dev @ J_dev
    g = db.g
    cog_db = gravity_cogs(db, dev.database_format, dev.database_file)
    k_b = np.array(db.hydrostatic_stiffness, dtype=float)
    for i, b in enumerate(dev.bodies):
        k = idx[i]
        if k is None:
            continue
        rows = slice(6 * k, 6 * k + 6)
        k_b[rows, rows] += gravity_stiffness(masses[i], b.cog, refs[i], g)
        k_b[rows, rows] -= gravity_stiffness(db.rho * vols[i], cog_db[k], refs[i], g)
    C = J.T @ k_b @ J
    for i, b in enumerate(dev.bodies):  # non-hydro bodies: their weight's restoring
        if idx[i] is None:
            C += (
                J_dev[6 * i : 6 * i + 6].T
                @ gravity_stiffness(masses[i], b.cog, refs[i], g)
                @ J_dev[6 * i : 6 * i + 6]
            )
    C += geometric_stiffness(kin, (db.rho * g * vols - masses * g))
    gen = np.asarray(db.generalized_stiffness, dtype=float)
    unlocked = device_kinematics(_unlocked(dev), refs).coordinate_names
    at_rest = all(j.pto.held_position == 0 for j in dev.joints if j.pto and j.pto.locked)
    if gen.shape == (len(unlocked),) * 2 and np.any(gen != 0) and at_rest:  # exact statics
        keep = [unlocked.index(c) for c in kin.coordinate_names]  # held joints: at 0, removed
        C = gen[np.ix_(keep, keep)].copy()
    model = DeviceModel(dev, db, kin, idx, masses, J, M, C, np.zeros_like(M), np.zeros_like(M))
    model.static_force = _static_force(dev, db, idx, J_dev, refs, masses, vols)
    model.body_stiffness, model.body_mass = k_b, m_dev
    model.net_up = db.rho * g * vols - masses * g
    _apply_pto(model)
    return model


def _unlocked(dev: Device) -> Device:
    """The device with no joint held (for the coordinates of a full generalized stiffness)."""
    import copy

    out = copy.deepcopy(dev)
    for j in out.joints:
        if j.pto is not None:
            j.pto.held = False
    return out


def _static_force(dev, db, idx, J_dev, refs, masses, vols) -> Array:
    """Q0 = J^T sum_b (buoyancy rho g V_b at its centre of buoyancy + weight at its cog), about
    each body's reference point (the database's cb; the reference point when it has none)."""
    from hexsim_common.frames import force_at_point

    f = np.zeros(J_dev.shape[0])
    cbs = np.asarray(db.centers_of_buoyancy, dtype=float)
    for i, b in enumerate(dev.bodies):
        k = idx[i]
        w = force_at_point(np.array([0.0, 0.0, -masses[i] * db.g]), b.cog, refs[i])
        if k is not None and vols[i] > 0:
            cb = cbs[k] if len(cbs) > k and np.any(cbs[k] != 0) else refs[i]
            w = w + force_at_point(np.array([0.0, 0.0, db.rho * db.g * vols[i]]), cb, refs[i])
        f[6 * i : 6 * i + 6] = w
    return J_dev.T @ f


def geometric_stiffness(kin: DeviceKinematics, net_up: Array, h: float = 1e-4) -> Array:
    """-d^2/dq^2 sum_b (net_up_b z) . r_b(q) at q = 0 by central differences (exact to O(h^2)
    for the rotation-matrix kinematics; the potential is smooth)."""
    n = kin.n_q

    def work(q: Array) -> float:
        return float(np.sum(net_up * kin.reference_positions(q)[:, 2]))

    K = np.zeros((n, n))
    e = np.eye(n) * h
    w0 = work(np.zeros(n))
    for i in range(n):
        for j in range(i, n):
            if i == j:
                d2 = (work(e[i]) - 2 * w0 + work(-e[i])) / h**2
            else:
                d2 = (
                    work(e[i] + e[j]) - work(e[i] - e[j]) - work(-e[i] + e[j]) + work(-e[i] - e[j])
                ) / (4 * h**2)
            K[i, j] = K[j, i] = -d2
    return K


def _apply_pto(model: DeviceModel) -> None:
    for j in model.device.joints:
        if j.pto is None or j.pto.locked:
            continue
        i = model.kin.joint_coordinates(j.name).start
        if j.pto.pi:  # held by a PI(D): kp, kd as stiffness and damping, ki on int q
            kp, ki, kd = j.pto.held_gains
            model.K_pto[i, i], model.B_pto[i, i] = kp, kd
            if model.Ki_pto is None:
                model.Ki_pto = np.zeros_like(model.K_pto)
            model.Ki_pto[i, i] = ki
            continue
        model.K_pto[i, i] = j.pto.stiffness
        if j.pto.damping == "optimal":
            if not isinstance(j.pto.optimal_period, float | int):
                raise HexsimInputError(
                    f"joint {j.name}.pto.optimal_period",
                    f"{j.pto.optimal_period!r}: the FMU's wave period (give one in seconds "
                    "outside an FMU)",
                )
            w = 2 * np.pi / j.pto.optimal_period
            lo, hi = float(model.db.omega[0]), float(model.db.omega[-1])
            if not lo <= w <= hi:  # as today's K_p,opt (pto_tuning.optimal_pto_damping)
                raise HexsimInputError(
                    f"joint {j.name}.pto.optimal_period",
                    f"{j.pto.optimal_period:g} s (omega {w:.3f} rad/s) is outside the "
                    f"database's {lo:.3f}..{hi:.3f} rad/s",
                )
            model.B_pto[i, i] = optimal_damping(
                w,
                model.M[i, i],
                model.added_mass(w)[i, i],
                model.damping(w)[i, i],
                model.C[i, i] + j.pto.stiffness,
            )
        else:
            model.B_pto[i, i] = float(j.pto.damping)
