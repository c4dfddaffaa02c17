"""Morison quadratic viscous drag on the hull's members and the flaps, from the design geometry.

Each member is cut into strips (about ``STRIP_LENGTH`` long, per member kind: a few metres,
short beside the ~25 m wavelength of a 4 s wave); a strip at rest point p on body b
(0 platform, 1..3 flaps) resists the velocity of the water relative to it along one or two
directions d (unit, at rest):

    plane entry     F = 1/2 rho Cd A s |s| d,            s = d . (v_wave(p, t) - v_p)
    cylinder pair   F = 1/2 rho Cd D L |s_perp| s_perp,  s_perp = (s_1, s_2) over the two
                    directions normal to the member's axis

with v_p = v_b + omega_b x (p - r_b) the strip's rigid velocity (r_b the body's reference point:
origin, hinges) and v_wave the undisturbed incident-wave particle velocity (linear Airy theory,
deep water, k = w^2 / g; the same components as the excitation), both at the rest geometry, as
the rest of the linear model. So s = Re(W z(t)) - G u with z = r(t) exp(-i w t) the waves'
phasors, W (strips x components) and G (strips x 9, = [d; (p - r_b) x d]^T J(0)) precomputed,
and the generalised force Q = G^T (c s |s|): one complex matrix-vector product per evaluation.

Drag coefficients (``MEMBER_CD``) and sources:

- central column, transverse: 0.56, the OC4-DeepCwind main column (Robertson et al. 2014,
  "Definition of the Semisubmersible Floating System for Phase II of OC4", NREL/TP-5000-60601,
  as in OpenFAST's OC4 semi HydroDyn input);
- ring pontoons and spokes, both transverse directions (horizontal: height w_z; vertical: width
  w_xy): 0.63, the OC4 pontoons and cross braces (same source; circular there, our sections are
  2 x 1 m rectangles, for which sharp-edged values are higher: a conservative choice);
- flaps, broadside (normal to the l_f x h_f faces): 2.0, the 2-D flat plate normal to the flow
  (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3; DNV-RP-C205 Table E-1: 1.9-2.0); edgewise and
  axial flow on the flaps are neglected.

Strips above the still-water level are dropped (no free-surface tracking); the flap strips keep
their rest pose (the flap angle does not turn them). The optional inertia correction (``ca``,
default 0: the BEM added mass already holds it) adds rho Ca V a_wave per strip, the undisturbed
acceleration's Froude-Krylov-like part, along the same directions.

:func:`equivalent_damping` gives the linearised equivalent (9 x 9) for a frequency-domain
model: each direction's 1/2 rho Cd A |s| replaced by 1/2 rho Cd A k with k = 8/(3 pi) |S|
(harmonic of amplitude S: equal energy per cycle) or sqrt(8/pi) sigma_s (Gaussian s of
standard deviation sigma_s: Borgman's stochastic linearisation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hydro_fmu.design.geometry import FLAP_AZIMUTHS_DEG, SIDE_AZIMUTHS_DEG, SPOKE_AZIMUTHS_DEG, unit
from hydro_fmu.design.platform import Design
from hydro_fmu.timedomain import kinematics as kin

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

STRIP_LENGTH = {"column": 2.0, "pontoon": 4.0, "spoke": 4.0, "flap": 2.0}  # m, target
MEMBER_CD = {"column": 0.56, "pontoon": 0.63, "spoke": 0.63, "flap": 2.0}
G = 9.81


@dataclass
class DragStrips:
    """Drag entries: one row per direction. Rows 0..2 n_pairs - 1 are the cylinder pairs
    (consecutive rows share one strip's |s_perp|), the rest plane entries."""

    body: NDArray[np.int64]  # (m,)
    point: Array  # (m, 3) rest position, global
    direction: Array  # (m, 3) unit
    coeff: Array  # (m,) 1/2 rho Cd A [kg/m]
    volume: Array  # (m,) strip volume [m^3] (inertia correction)
    member: list[str]  # (m,) member kind of each row
    n_pairs: int  # cylinder pairs (2 n_pairs rows)

    @property
    def n(self) -> int:
        return len(self.body)


def _column(d: Design, rho: float, rows: list) -> None:
    """The central column from the keel to the still-water level: cylinder pairs (x, y)."""
    n = max(1, round(-d.z_dr / STRIP_LENGTH["column"]))
    dz = -d.z_dr / n
    c = 0.5 * rho * MEMBER_CD["column"] * d.d_c * dz
    vol = math.pi * d.d_c**2 / 4 * dz
    for k in range(n):
        p = np.array([0.0, 0.0, d.z_dr + (k + 0.5) * dz])
        for e in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
            rows.append((0, p, e, c, vol, "column"))


def _boxes(d: Design, rho: float, rows: list) -> None:
    """Ring pontoons and spokes: per strip, horizontal-normal and vertical entries."""
    a = d.apothem
    zc = d.z_dr + 0.5 * d.w_z
    ez = np.array([0.0, 0.0, 1.0])
    members = []
    for az in SIDE_AZIMUTHS_DEG:  # along the side, centred on the apothem
        nrm = unit(az)
        t = np.cross(ez, nrm)
        members.append(("pontoon", a * nrm, t, d.l_s, nrm))
    r0 = d.d_c / 2
    r1 = a / math.cos(math.radians(30.0))
    for az in SPOKE_AZIMUTHS_DEG:  # from the column to the ring
        t = unit(az)
        members.append(("spoke", 0.5 * (r0 + r1) * t, t, r1 - r0, np.cross(ez, t)))
    for kind, centre, t, length, side in members:
        n = max(1, round(length / STRIP_LENGTH[kind]))
        ds = length / n
        cd = MEMBER_CD[kind]
        vol = d.w_xy * d.w_z * ds
        for k in range(n):
            p = centre + (-0.5 * length + (k + 0.5) * ds) * t + np.array([0.0, 0.0, zc])
            rows.append((0, p, side, 0.5 * rho * cd * d.w_z * ds, vol, kind))
            rows.append((0, p, ez, 0.5 * rho * cd * d.w_xy * ds, vol, kind))


def _flaps(d: Design, rho: float, rows: list) -> None:
    """Each flap's broadside, strips over its submerged height."""
    top = min(d.z_hinge + d.h_f, 0.0)
    wet = top - d.z_hinge
    if wet <= 0:
        return
    n = max(1, round(wet / STRIP_LENGTH["flap"]))
    dz = wet / n
    for i, az in enumerate(FLAP_AZIMUTHS_DEG):
        nrm = unit(az)
        for k in range(n):
            p = d.apothem * nrm + np.array([0.0, 0.0, d.z_hinge + (k + 0.5) * dz])
            c = 0.5 * rho * MEMBER_CD["flap"] * d.l_f * dz
            rows.append((i + 1, p, nrm, c, d.l_f * d.w_f * dz, "flap"))


def drag_strips(design: Design, rho: float = 1025.0, flaps: bool = True) -> DragStrips:
    """The drag entries of ``design`` (column pairs first, then the boxes and the flaps)."""
    pairs: list = []
    plane: list = []
    _column(design, rho, pairs)
    _boxes(design, rho, plane)
    if flaps:
        _flaps(design, rho, plane)
    rows = pairs + plane
    return DragStrips(
        body=np.array([r[0] for r in rows], dtype=np.int64),
        point=np.array([r[1] for r in rows], dtype=float),
        direction=np.array([r[2] for r in rows], dtype=float),
        coeff=np.array([r[3] for r in rows], dtype=float),
        volume=np.array([r[4] for r in rows], dtype=float),
        member=[r[5] for r in rows],
        n_pairs=len(pairs) // 2,
    )


def strip_jacobian(strips: DragStrips, hinge_points: Array, hinge_axes: Array) -> Array:
    """G (m, 9) of the platform and flaps (``strip_jacobian_of`` with J(0), refs origin, hinges)."""
    J = kin.body_jacobian(np.zeros(kin.N_Q), hinge_points, hinge_axes)
    refs = np.vstack([np.zeros(3), np.asarray(hinge_points, dtype=float)])
    return strip_jacobian_of(strips, refs, J)


def strip_jacobian_of(strips: DragStrips, reference_points: Array, body_map: Array) -> Array:
    """G (m, n): the velocity of each strip along its direction per generalised velocity,
    d . (v_b + omega_b x (p - r_b)) = [d; (p - r_b) x d] . J_b u (rest geometry), with J_b the
    rows 6 b .. 6 b + 5 of ``body_map`` (velocity of r_b, angular velocity per u)."""
    r = strips.point - np.asarray(reference_points, dtype=float)[strips.body]
    six = np.hstack([strips.direction, np.cross(r, strips.direction)])  # (m, 6)
    G = np.zeros((strips.n, body_map.shape[1]))
    for b in np.unique(strips.body):
        sel = strips.body == b
        G[sel] = six[sel] @ body_map[6 * b : 6 * b + 6]
    return G


def wave_velocity_matrix(
    strips: DragStrips, omega: Array, amplitude: CArray, heading: float, g: float = G
) -> CArray:
    """W (m, N): d . v_wave(p, t) = Re(W exp(-i w t)) of linear deep-water waves with complex
    amplitudes a_k at the origin travelling toward ``heading`` (eta = Re(a e^{i(k.x - w t)}):
    horizontal velocity w a e^{kz} along the heading, vertical -i w a e^{kz})."""
    w = np.asarray(omega, dtype=float)
    if w.size == 0:
        return np.zeros((strips.n, 0), dtype=complex)
    k = w**2 / g
    eb = np.array([math.cos(heading), math.sin(heading)])
    p, d = strips.point, strips.direction
    x = p[:, :2] @ eb  # (m,)
    spatial = np.exp(np.outer(p[:, 2], k) + 1j * np.outer(x, k))  # (m, N), z <= 0
    proj = (d[:, :2] @ eb)[:, None] - 1j * d[:, 2][:, None]
    return proj * spatial * (w * np.asarray(amplitude))[None, :]


class StripDrag:
    """The drag force of a set of strips on generalised coordinates whose strip Jacobian is
    ``jacobian`` (G, see :func:`strip_jacobian_of`): :meth:`force` (t, u) -> Q (n,)."""

    def __init__(self, strips: DragStrips, jacobian: Array, rho: float = 1025.0, ca: float = 0.0):
        self.strips = strips
        self.G = np.ascontiguousarray(jacobian)
        self.GT = np.ascontiguousarray(self.G.T)
        self._negG = -self.G  # s = -(G u) in one product (negation is exact)
        self.c = strips.coeff.copy()
        self.np2 = n2 = 2 * strips.n_pairs
        # |s_perp|^2 of each pair on both its rows in one product: the pair's two squares
        # summed exactly as s1^2 + s2^2 (the other terms are exact zeros)
        self._pair_sum = np.kron(np.eye(n2 // 2), np.ones((2, 2)))
        self.rho, self.ca = float(rho), float(ca)
        self.set_waves(np.zeros(0), np.zeros(0, complex), 0.0)

    def set_waves(self, omega: Array, amplitude: CArray, heading: float, ramp=None) -> None:
        """The incident components (those of the excitation) and their ramp r(t)."""
        self.omega = np.asarray(omega, dtype=float)
        self.W = np.ascontiguousarray(
            wave_velocity_matrix(self.strips, self.omega, amplitude, heading)
        )
        self._miw = -1j * self.omega
        self.ramp = ramp
        # per distinct strip point one complex product: V = P z, whose real part is the
        # horizontal velocity along the heading and imaginary part the vertical one (W's rows
        # are (d_h - i d_z) times the point's row)
        pts, self._at = np.unique(self.strips.point, axis=0, return_inverse=True)
        self._at = self._at.ravel()
        one = DragStrips(
            np.zeros(len(pts), dtype=np.int64), pts, np.tile([math.cos(heading),
            math.sin(heading), 0.0], (len(pts), 1)), np.zeros(len(pts)), np.zeros(len(pts)),
            [""] * len(pts), 0,
        )  # fmt: skip
        P = wave_velocity_matrix(one, self.omega, amplitude, heading)
        # points with the same row (e.g. mirror images across the heading) share one product
        if self.omega.size:
            P, same = np.unique(P, axis=0, return_inverse=True)
            self._at = same.ravel()[self._at]
        self._P = np.ascontiguousarray(P)
        eb = np.array([math.cos(heading), math.sin(heading)])
        self._dh = self.strips.direction[:, :2] @ eb
        self._dz = self.strips.direction[:, 2].copy()
        # inertia correction: rho Ca V d . a_wave, a_wave = Re(-i w W e^{-i w t})
        self._Wa = None
        if self.ca and self.omega.size:
            self._Wa = (self.rho * self.ca * self.strips.volume)[:, None] * (
                self.W * self._miw[None, :]
            )

    @property
    def wave_rows(self) -> CArray:
        """P (points, N): the products V = P exp(-i w t) that :meth:`force` takes as ``wave``."""
        return self._P

    def relative_velocity(
        self, t: float, u: Array, phasor: CArray | None = None, wave: CArray | None = None
    ) -> Array:
        """s (m,): the water's velocity relative to each strip along its direction (``phasor``:
        exp(-i w t); ``wave``: :attr:`wave_rows` times it, if known)."""
        s = self._negG @ u
        if self.omega.size:
            if wave is None:
                wave = self._P @ (np.exp(self._miw * t) if phasor is None else phasor)
            v = wave[self._at]  # V at each entry's point
            w = self._dh * v.real
            w += self._dz * v.imag
            r = 1.0 if self.ramp is None else self.ramp(t)
            if r != 1.0:
                w *= r
            s += w
        return s

    def force(
        self, t: float, u: Array, phasor: CArray | None = None, wave: CArray | None = None
    ) -> Array:
        """Generalised drag force Q (n,) at time t and velocity u (``phasor``: exp(-i w t);
        ``wave``: :attr:`wave_rows` times it, if known)."""
        return self.GT @ self.strip_forces(t, u, phasor, wave)

    def strip_forces(
        self, t: float, u: Array, phasor: CArray | None = None, wave: CArray | None = None
    ) -> Array:
        """The force (m,) of each entry along its direction at time t and velocity u."""
        s = self.relative_velocity(t, u, phasor, wave)
        f = np.abs(s)
        n2 = self.np2
        if n2:  # |s_perp| of each pair, on both its rows
            sq = s[:n2] * s[:n2]
            np.sqrt(self._pair_sum @ sq, out=f[:n2])
        f *= self.c
        f *= s
        if self._Wa is not None:
            z = np.exp(self._miw * t) if phasor is None else phasor
            r = 1.0 if self.ramp is None else self.ramp(t)
            f += r * (self._Wa @ z).real
        return f


class MorisonDrag(StripDrag):
    """The drag force of a set of strips on the 9-DOF model: :meth:`force` (t, u) -> Q (9,)."""

    def __init__(
        self,
        strips: DragStrips,
        hinge_points: Array,
        hinge_axes: Array,
        rho: float = 1025.0,
        ca: float = 0.0,
    ):
        super().__init__(strips, strip_jacobian(strips, hinge_points, hinge_axes), rho, ca)


def linear_coefficients(drag: StripDrag, speed: Array, stochastic: bool = False) -> Array:
    """c k per entry (m,): the linear damping coefficient replacing c |s|, from ``speed``: the
    amplitude |S| of a harmonic relative velocity (k = 8/(3 pi) |S|, equal dissipation per
    cycle, the fundamental's describing function) or, with ``stochastic``, its standard
    deviation (k = sqrt(8/pi) sigma, Borgman). Cylinder pairs take the magnitude over the pair."""
    v = np.abs(np.asarray(speed))
    n2 = drag.np2
    if n2:
        pair = v[:n2].reshape(-1, 2)
        v = v.astype(float)
        v[:n2] = np.repeat(np.sqrt(pair[:, 0] ** 2 + pair[:, 1] ** 2), 2)
    return drag.c * (math.sqrt(8 / math.pi) if stochastic else 8 / (3 * math.pi)) * v


def equivalent_damping(drag: MorisonDrag, speed: Array, stochastic: bool = False) -> Array:
    """Linearised drag damping B_eq (9 x 9) = G^T diag(c k) G (see :func:`linear_coefficients`)."""
    ck = linear_coefficients(drag, speed, stochastic)
    return drag.GT @ (ck[:, None] * drag.G)


def linearised_response(
    model,
    drag: MorisonDrag,
    omega: float,
    heading: float,
    amplitude: float,
    pto=None,
    external_stiffness: Array | None = None,
    iterations: int = 50,
    rtol: float = 1e-8,
) -> CArray:
    """Motion X (9,) in a regular wave of ``amplitude`` [m] with the drag linearised, solved
    in the frequency domain (capytaine's exp(-i w t)): the relative-velocity amplitudes
    S = W a - G (-i w X) give B_eq = G^T diag(c k) G and the drag excitation G^T diag(c k) W a,
    iterated to a fixed point on |S|:

        [-w^2 (M + A) - i w (B + B_pto + B_eq) + C + K_pto (+ K_ext)] X = a F + G^T c k W a
    """
    from hydro_fmu.timedomain.pto import PTOSettings
    from hydro_fmu.timedomain.reduction import pto_matrices
    from hydro_fmu.timedomain.waves import interpolate_excitation

    a, b = model.interp(omega)
    kp, bp = pto_matrices(pto or PTOSettings())
    f = (
        amplitude
        * interpolate_excitation(model.omega, model.headings, model.excitation, [omega], heading)[0]
    )
    z = -(omega**2) * (model.mass + a) - 1j * omega * (b + bp) + model.stiffness + kp
    if external_stiffness is not None:
        z[:6, :6] += external_stiffness
    w_amp = wave_velocity_matrix(drag.strips, np.array([omega]), np.array([amplitude]), heading)
    w_amp = w_amp[:, 0]
    x = np.linalg.solve(z, f)
    for _ in range(iterations):
        s = w_amp - drag.G @ (-1j * omega * x)
        ck = linear_coefficients(drag, s)
        beq = drag.GT @ (ck[:, None] * drag.G)
        x_new = np.linalg.solve(z - 1j * omega * beq, f + drag.GT @ (ck * w_amp))
        done = np.abs(x_new - x).max() <= rtol * np.abs(x_new).max()
        x = 0.5 * (x + x_new)  # relaxed: the fixed point of the amplitude-dependent damping
        if done:
            break
    return x
