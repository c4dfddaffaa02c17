"""The flexible tower: its first bending modes fore-aft and side-side, driven by the platform.

The tower is a cantilever clamped to the deck (the platform's rigid body), of the tapered tube of
``hexsim_common.tower`` (EI(s), mass per length mu(s) from the outer diameter and wall, both linear
in height) with the RNA at its top: a tip mass m_t at e_t above the top and a tip rotational
inertia J_t about its centre of mass (the NREL 5 MW's, 2.353e7 kg m^2 in pitch for the fore-aft
modes and 4.370e7 in roll for the side-side ones, NREL's BModes tower-top inertia; the paper's RNA
point mass sits at the tower top, e_t = 0). Its deflection u(s, t) = sum_k phi_k(s) q_k(t) (s
above the base, phi_k(L) = 1) in the platform frame, one set of modes fore-aft (body x) and one
side-side (body y).

Rayleigh-Ritz with the clamped-base polynomials psi_j = (s / L)^(j + 1), j = 1..n:

    K_ij = int EI psi_i'' psi_j'' ds - int N(s) psi_i' psi_j' ds    (N: the weight above s)
    M_ij = int mu psi_i psi_j ds + m_t r_i r_j + J_t psi_i'(L) psi_j'(L),  r = psi(L) + e_t psi'(L)

and K v = w^2 M v. The platform moves the base: a rigid-body effective acceleration (acceleration
minus gravity, platform frame) e(s) = e_b + e_1 s along the tower, e_1 the rotational part. Each
mode is a damped oscillator

    m_k (q_k'' + 2 zeta w_k q_k' + w_k^2 q_k) = -(L0_k e_b + H_k e_1) + F_aero,k
    L0_k = int phi_k dm + m_t r_k,  H_k = int s phi_k dm + m_t (L + e_t) r_k + J_t phi_k'(L)

integrated exactly over each step with the forcing linear in time (first-order hold). The
tower-base moment by force summation (the mode-acceleration method): that of the rigid tower (the
quasi-static part of every mode) plus the inertia of the elastic motion sum_k H_k q_k'' and the
weight's moment on the deflected tower (P-delta, - e_z L0_k q_k). A base shock much shorter than
the modes' periods is thereby filtered the way the tower filters it: only the part of the tower's
mass that the modes kept leave out (sum_k L0_k H_k / m_k of sum s dm; 0.3 % with two modes) still
sees the base's acceleration at once.

The rotor damps the fore-aft modes: the hub's elastic velocity u_hub' changes the apparent wind,
quasi-steadily dT = -(2 T / V) u_hub' at constant thrust coefficient (V the wind normal to the
rotor; 7.5 % of critical on the first mode at rated thrust, ~0.3 % parked at 40 m/s); 1 % of
critical structural damping on every mode (``hexsim_common.tower.DAMPING_RATIO``).

Left out: the tower's feedback on the platform (the hydro FMU carries the tower as a rigid mass):
the modes are those of a tower clamped to the deck, driven by the platform's acceleration as the
hydro FMU computes it (with a rigid tower). On this platform the turbine is a large part of the
pitch inertia (3.3e9 of 9.1e9 kg m^2 with the added mass at infinite frequency): with the
platform's inertia fed back (modal mass m - B^T (M + A_inf)^-1_(surge, pitch) B, B the modes'
coupling L0_k, H_k + z_base L0_k) the first mode is at 0.58 Hz instead of 0.385 Hz, and a hull
velocity kick rings the base moment 1.5 times as much (1.8e8 vs 1.2e8 N m per m/s, 3 modes);
nor is the platform's radiation damping at that frequency seen.
"""

from __future__ import annotations

import ctypes
import math
import struct
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hexsim_common import tower
from hexsim_common.errors import HexsimInputError
from turbine_fmu.kernels import tower_stepper

G = 9.81
# the NREL 5 MW's RNA inertia about its centre of mass (BModes tower-top input, Jonkman on the NREL
# forum, "Tower eigenfrequencies of NREL 5MW turbine"): about y (fore-aft rocking), about x
RNA_INERTIA_FA = 2.353e7  # [kg m^2]
RNA_INERTIA_SS = 4.370e7  # [kg m^2]


@dataclass(frozen=True)
class Modes:
    """Bending modes of a clamped cantilever (first ``len(omega)``), normalised to phi(L) = 1."""

    length: float  # [m]
    omega: tuple[float, ...]  # natural frequencies [rad/s]
    mass: tuple[float, ...]  # modal mass [kg]
    l0: tuple[float, ...]  # translation participation int phi dm (+ tip) [kg]
    h: tuple[float, ...]  # rotation participation int s phi dm (+ tip) [kg m]
    slope_top: tuple[float, ...]  # phi'(L) [1/m]
    coeffs: tuple[tuple[float, ...], ...]  # phi_k = sum_j coeffs[k][j] (s / L)^(j + 2)
    rigid_s1: float  # int s dm + m_t (L + e_t) of the whole tower [kg m]

    def shape(self, k: int, s: float) -> float:
        """phi_k(s) (s above the base, 0..L)."""
        x = s / self.length
        return sum(c * x ** (j + 2) for j, c in enumerate(self.coeffs[k]))

    @property
    def frequencies_hz(self) -> tuple[float, ...]:
        return tuple(w / (2 * math.pi) for w in self.omega)


def rayleigh_ritz(
    length: float,
    ei: Callable[[np.ndarray], np.ndarray],
    mu: Callable[[np.ndarray], np.ndarray],
    tip_mass: float,
    tip_inertia: float = 0.0,
    tip_offset: float = 0.0,
    gravity: float = G,
    n_modes: int = 3,
    n_shape: int = 8,
    n_gauss: int = 64,
) -> Modes:
    """The first ``n_modes`` bending modes of a cantilever clamped at s = 0 with EI(s) [N m^2] and
    mass per length mu(s) [kg/m] (vectorised callables), a tip mass [kg] ``tip_offset`` [m] above
    s = L and its rotational inertia [kg m^2] about itself, softened by the weight above each
    section (``gravity`` 0: none)."""
    for name, v in (("length", length), ("tip_mass", tip_mass), ("tip_inertia", tip_inertia)):
        if not math.isfinite(v) or v < 0 or (name == "length" and v == 0):
            raise HexsimInputError(f"tower {name}", f"must be finite and positive, got {v}")
    if not 1 <= n_modes < n_shape:
        raise HexsimInputError("n_modes", f"must be 1..{n_shape - 1}, got {n_modes}")
    g, w = np.polynomial.legendre.leggauss(n_gauss)
    x = 0.5 * (g + 1.0)
    w = 0.5 * w * length
    s = x * length
    p = np.arange(2, n_shape + 2)  # exponents of psi_j = x^p
    psi = x[:, None] ** p
    d1 = p * x[:, None] ** (p - 1) / length
    d2 = p * (p - 1) * x[:, None] ** (p - 2) / length**2
    m_s = np.asarray(mu(s), dtype=float)
    ei_s = np.asarray(ei(s), dtype=float)
    if np.any(m_s <= 0) or np.any(ei_s <= 0):
        raise HexsimInputError("tower section", "EI and mass per length must be > 0")
    # weight above each section: tip + int_s^L mu (the Gauss nodes' cumulative sum from the top,
    # each node's own half-slice counted)
    dm = m_s * w
    above = np.cumsum(dm[::-1])[::-1] - 0.5 * dm
    axial = gravity * (tip_mass + above)
    K = (d2 * (ei_s * w)[:, None]).T @ d2 - (d1 * (axial * w)[:, None]).T @ d1
    tip_psi, tip_d1 = np.ones(n_shape), p / length
    tip_r = tip_psi + tip_offset * tip_d1  # the tip mass's displacement per psi_j
    M = (psi * dm[:, None]).T @ psi + tip_mass * np.outer(tip_r, tip_r)
    M += tip_inertia * np.outer(tip_d1, tip_d1)
    from scipy.linalg import eigh

    lam, vec = eigh(K, M)
    if lam[0] <= 0:
        raise HexsimInputError("tower", "buckles under its own weight and the tip mass")
    omega, mass, l0, h, slope, coeffs = [], [], [], [], [], []
    for k in range(n_modes):
        v = vec[:, k] / (tip_psi @ vec[:, k])  # phi(L) = 1
        phi = psi @ v
        omega.append(float(math.sqrt(lam[k])))
        mass.append(float(v @ M @ v))
        r = float(tip_r @ v)
        l0.append(float(dm @ phi + tip_mass * r))
        h.append(float(dm @ (s * phi) + tip_mass * (length + tip_offset) * r
                       + tip_inertia * (tip_d1 @ v)))  # fmt: skip
        slope.append(float(tip_d1 @ v))
        coeffs.append(tuple(float(c) for c in v))
    return Modes(
        length=float(length),
        omega=tuple(omega),
        mass=tuple(mass),
        l0=tuple(l0),
        h=tuple(h),
        slope_top=tuple(slope),
        coeffs=tuple(coeffs),
        rigid_s1=float(dm @ s + tip_mass * (length + tip_offset)),
    )


def tube_modes(spec, n_modes: int = 3, side_side: bool = False, gravity: float = G) -> Modes:
    """The fore-aft (or ``side_side``) modes of the spec's tower (a tube with diameter and wall
    linear in height, E and the density of ``hexsim_common.tower``, the mass scaled to
    ``spec.tower_mass``) carrying the RNA (``spec.rna_mass`` at ``spec.rna_cog``, the NREL 5 MW's
    tower-top inertia ``RNA_INERTIA_SS`` or ``RNA_INERTIA_FA``)."""
    length = spec.tower_top - spec.tower_base
    db, dt_ = spec.tower_base_diameter, spec.tower_top_diameter
    tb, tt = spec.tower_base_thickness, spec.tower_top_thickness

    def dims(s):
        x = np.asarray(s) / length
        d = db + x * (dt_ - db)
        return d, d - 2 * (tb + x * (tt - tb))

    def ei(s):
        d, di = dims(s)
        return tower.YOUNGS_MODULUS * math.pi / 64 * (d**4 - di**4)

    tube_mass = tower.mass_and_cog(spec.tower_base, length, db, dt_, tb, tt)[0]
    scale = spec.tower_mass / tube_mass

    def mu(s):
        d, di = dims(s)
        return scale * tower.DENSITY * math.pi / 4 * (d**2 - di**2)

    return rayleigh_ritz(
        length, ei, mu, spec.rna_mass, RNA_INERTIA_SS if side_side else RNA_INERTIA_FA,
        tip_offset=spec.rna_cog - spec.tower_top, gravity=gravity, n_modes=n_modes,
    )  # fmt: skip


def foh_step(omega: float, zeta: float, h: float) -> tuple[float, ...]:
    """Exact step of q'' + 2 zeta w q' + w^2 q = f(t), f linear from f0 to f1 over h:
    (q1, v1) = (a q0 + b v0 + c f0 + d f1, e q0 + f v0 + g f0 + i f1); the 8 coefficients
    (Python floats: the step's arithmetic on numpy scalars would be several times slower)."""
    from scipy.linalg import expm

    A = np.zeros((4, 4))
    A[0, 1] = 1.0
    A[1, 0], A[1, 1], A[1, 2] = -(omega**2), -2 * zeta * omega, 1.0
    A[2, 3] = 1.0  # f' = (f1 - f0) / h, constant
    E = expm(A * h)
    g0 = E[:2, 2] - E[:2, 3] / h
    g1 = E[:2, 3] / h
    return tuple(float(x) for x in (E[0, 0], E[0, 1], g0[0], g1[0], E[1, 0], E[1, 1], g0[1], g1[1]))


class TowerDynamics:
    """The modal states of the fore-aft and side-side modes (plain floats in the step)."""

    def __init__(self, fore_aft: Modes, side_side: Modes,
                 damping_ratio: float = tower.DAMPING_RATIO):  # fmt: skip
        if not 0 <= damping_ratio < 1:
            raise HexsimInputError("tower damping_ratio", f"must be in [0, 1), got {damping_ratio}")
        if len(fore_aft.omega) != len(side_side.omega):
            raise HexsimInputError("tower modes", "as many fore-aft as side-side modes")
        self.modes = (fore_aft, side_side)
        self.zeta = z = float(damping_ratio)
        n = len(fore_aft.omega)
        # per direction, one tuple per mode: (L0, H, phi'(L), modal mass, 2 zeta w, w^2)
        self._modal = tuple(
            tuple(zip(md.l0, md.h, md.slope_top, md.mass, [2 * z * w for w in md.omega],
                      [w * w for w in md.omega], strict=True))
            for md in self.modes
        )  # fmt: skip
        self._steps: dict[float, tuple[tuple, tuple]] = {}
        self._shapes: dict[tuple[int, float], tuple[float, ...]] = {}  # (direction, s) -> phi_k(s)
        self._levers: dict[tuple[int, float], tuple[float, ...]] = {}  # 1 + z_hub phi_k'(L)
        self._fused: dict[tuple[float, float, float], tuple] = {}  # (h, s, z_hub) -> kernel's
        self._kernel = tower_stepper()
        if self._kernel is not None:  # one buffer: its 13 inputs, the state (6 n), 2 moments
            buf = (ctypes.c_double * (13 + 6 * n + 2))()
            at, size = ctypes.addressof(buf), ctypes.sizeof(ctypes.c_double)
            self._c = (buf, n, (2 * n, 3 * n, 4 * n, 5 * n), (
                struct.Struct(f"{13 + 6 * n}d").pack_into,
                struct.Struct(f"{6 * n + 2}d").unpack_from, 13 * size, at, at + 13 * size,
                at + (13 + 6 * n) * size))  # fmt: skip
        # per direction (0 fore-aft, 1 side-side): q, q', forcing per unit modal mass
        self.q = [[0.0] * n, [0.0] * n]
        self.v = [[0.0] * n, [0.0] * n]
        self.f = [[0.0] * n, [0.0] * n]
        self.started = False

    def forces(self, d: int, e_b: float, e_1: float, f_top: float, m_top: float, f_s: float,
               s: float, c_hub: float = 0.0, z_hub: float = 0.0) -> list[float]:  # fmt: skip
        """Modal forces per unit modal mass [m/s^2] of direction d (0 fore-aft, 1 side-side):
        base effective acceleration e_b, its gradient e_1 (rotation), a force f_top and a moment
        m_top (in the sense of the slope) at the tower top, a force f_s at s above the base, and
        the rotor's aerodynamic damping c_hub [N s/m] on the elastic velocity of the hub z_hub
        above the top (quasi-steady, from the modal velocities at the last step)."""
        phi = self._shapes.get((d, s))
        if phi is None:
            md = self.modes[d]
            phi = self._shapes[d, s] = tuple(md.shape(k, s) for k in range(len(md.omega)))
        f_top_all = f_top
        if c_hub != 0.0:
            lever = self._levers.get((d, z_hub))
            if lever is None:
                lever = self._levers[d, z_hub] = tuple(
                    1.0 + z_hub * sl for sl in self.modes[d].slope_top
                )
            f_top_all -= c_hub * sum([vk * c for vk, c in zip(self.v[d], lever, strict=True)])
            m_top = m_top + z_hub * (f_top_all - f_top)
        return [
            (-(l0 * e_b + h * e_1) + f_top_all + sl * m_top + p * f_s) / m
            for (l0, h, sl, m, _, _), p in zip(self._modal[d], phi, strict=True)
        ]

    def advance(self, f_fa: list[float], f_ss: list[float], h: float) -> None:
        """Step from the last forcing to (f_fa, f_ss) over h [s] (forcing linear in between).
        h = 0 before the first step puts the tower in static equilibrium under the forcing; after
        it, h = 0 changes nothing (an evaluation without a step, e.g. after a state restore,
        keeps the state's forcing: its aerodynamic damping was taken at the step's start)."""
        if h <= 0.0:
            if not self.started:
                for d, f in enumerate((f_fa, f_ss)):
                    w = self.modes[d].omega
                    self.q[d] = [f[k] / w[k] ** 2 for k in range(len(w))]
                    self.v[d] = [0.0] * len(w)
                self.f = [list(f_fa), list(f_ss)]
            return
        self.started = True
        steps = self._steps.get(h)
        if steps is None:
            steps = self._steps[h] = tuple(
                tuple(foh_step(wk, self.zeta, h) for wk in md.omega) for md in self.modes
            )
        for d, f in enumerate((f_fa, f_ss)):
            q, v = [], []
            for (a, b, c, e, g, i, j, l_), qk, vk, f0k, fk in zip(
                steps[d], self.q[d], self.v[d], self.f[d], f, strict=True
            ):
                q.append(a * qk + b * vk + c * f0k + e * fk)
                v.append(g * qk + i * vk + j * f0k + l_ * fk)
            self.q[d], self.v[d] = q, v
        self.f = [list(f_fa), list(f_ss)]

    def base_moments(self, e_z: float) -> tuple[float, float]:
        """The elastic parts of the tower-base moment (about body y, body x) [N m]: the inertia of
        the modal accelerations and the P-delta of the effective vertical acceleration e_z."""
        out = []
        for d in (0, 1):
            m = 0.0
            for (l0, h, _, _, c2, w2), fk, vk, qk in zip(
                self._modal[d], self.f[d], self.v[d], self.q[d], strict=True
            ):
                m += h * (fk - c2 * vk - w2 * qk) - e_z * l0 * qk
            out.append(m)
        return out[0], -out[1]

    def step_loads(self, h: float, fa: tuple[float, ...], ss: tuple[float, ...],
                   e_z: float) -> tuple[float, float]:  # fmt: skip
        """``advance(forces(0, *fa), forces(1, *ss), h)`` then ``base_moments(e_z)``: the turbine's
        step, by the compiled kernel of ``turbine_fmu.kernels`` (the same arithmetic in one pass
        over the modes, the same numbers) where it loads, else by those methods; ``fa`` = (e_b,
        e_1, f_top, m_top, f_s, s, c_hub, z_hub), ``ss`` = (e_b, e_1, f_top, m_top, f_s) at the
        same s."""
        kernel = self._kernel
        if h <= 0.0 or kernel is None:  # the plain methods (no compiled step on this platform)
            self.advance(self.forces(0, *fa), self.forces(1, *ss, fa[5]), h)
            return self.base_moments(e_z)
        e_b, e_1, f_top, m_top, f_s, s, c_hub, z_hub = fa
        flat = self._fused.get((h, s, z_hub))
        if flat is None:
            flat = self._fused[h, s, z_hub] = self._fused_constants(h, s, z_hub)
        q, v, f = self.q, self.v, self.f
        (q0, q1), (v0, v1), (f0, f1) = q, v, f
        buf, n, (n2, n3, n4, n5), (pack, unpack, skip, buf_at, state_at, out_at) = self._c
        pack(buf, 0, e_b, e_1, f_top, m_top, f_s, c_hub, z_hub, *ss, e_z, *q0, *v0, *f0, *q1,
             *v1, *f1)  # fmt: skip
        kernel(flat[1], n, buf_at, state_at, out_at)
        x = list(unpack(buf, skip))  # the state and the moments
        m_fa, m_ss = x[-2:]
        q[0], v[0], f[0], q[1], v[1], f[1] = x[:n], x[n:n2], x[n2:n3], x[n3:n4], x[n4:n5], \
            x[n5:-2]  # fmt: skip
        self.started = True
        return m_fa, -m_ss

    def _fused_constants(self, h: float, s: float, z_hub: float) -> tuple:
        """The compiled step's constants as a C array and its address: per direction and mode
        L0, H, phi'(L), modal mass, 2 zeta w, w^2, phi(s) and the 8 step coefficients of
        :func:`foh_step`, then the fore-aft hub levers 1 + z_hub phi'(L)."""
        flat = []
        for d, md in enumerate(self.modes):
            for c, k in zip(self._modal[d], range(len(md.omega)), strict=True):
                flat += (*c, md.shape(k, s), *foh_step(md.omega[k], self.zeta, h))
        flat += (1.0 + z_hub * sl for sl in self.modes[0].slope_top)
        flat_c = (ctypes.c_double * len(flat))(*flat)
        return flat_c, ctypes.addressof(flat_c)

    def tip_deflection(self) -> tuple[float, float]:
        """Tower-top deflection fore-aft, side-side [m] (platform frame)."""
        return sum(self.q[0]), sum(self.q[1])

    def get_state(self) -> dict:
        return {"q": [list(x) for x in self.q], "v": [list(x) for x in self.v],
                "f": [list(x) for x in self.f], "started": self.started}  # fmt: skip

    def set_state(self, st: dict) -> None:
        self.q = [list(x) for x in st["q"]]
        self.v = [list(x) for x in st["v"]]
        self.f = [list(x) for x in st["f"]]
        self.started = bool(st["started"])
