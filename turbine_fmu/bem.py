"""Steady blade-element-momentum (BEM) solver, vectorised over operating points and span.

The formulation is Ning's single-residual BEM (as in CCBlade and AeroDyn v15): the inflow angle
phi solves R(phi) = sin(phi)/(1 - a) - cos(phi)/lambda_r * (1 - k') = 0, with Prandtl tip and hub
losses F, the Glauert correction in Buhl's form for high induction (k > 2/3), and tangential
induction. phi is found by bisection on the brackets CCBlade uses, for all blade elements of all
operating points at once. Precone is included; shaft tilt, yaw, shear and Reynolds effects are not
(the tables depend on tip-speed ratio and pitch only).

Reference: S. A. Ning, "A simple solution method for the blade element momentum equations with
guaranteed convergence", Wind Energy 17 (2014) 1327-1345.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from turbine_fmu.aerodyn_io import Blade, Polar

_EPS = 1e-6


@dataclass
class Rotor:
    """A rotor for the BEM solve: blade nodes at radius r (from the rotor apex, along the blade)."""

    r: np.ndarray  # [m] node radii (hub radius + span)
    chord: np.ndarray
    twist: np.ndarray  # [rad]
    polars: list[Polar]
    airfoil_id: np.ndarray
    hub_radius: float
    tip_radius: float
    n_blades: int = 3
    precone: float = np.radians(2.5)
    rho: float = 1.225

    @classmethod
    def from_blade(cls, blade: Blade, polars: list[Polar], hub_radius: float, **kw) -> Rotor:
        r = hub_radius + blade.span
        tip = float(r[-1])
        return cls(r, blade.chord, blade.twist, polars, blade.airfoil_id, hub_radius, tip, **kw)


class _PolarTable:
    """Cl, Cd of every node on one uniform angle-of-attack grid, for vectorised look-up."""

    def __init__(self, rotor: Rotor, nodes: np.ndarray, step: float = np.radians(0.1)):
        self.a0 = -np.pi
        self.step = step
        grid = np.arange(-np.pi, np.pi + step, step)
        self.n = grid.size
        cl, cd = [], []
        for i in nodes:
            p = rotor.polars[rotor.airfoil_id[i]]
            cl.append(np.interp(grid, p.alpha, p.cl, period=2 * np.pi))
            cd.append(np.interp(grid, p.alpha, p.cd, period=2 * np.pi))
        self.cl = np.array(cl).ravel()
        self.cd = np.array(cd).ravel()

    def __call__(self, alpha: np.ndarray, node: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a = np.mod(alpha - self.a0, 2 * np.pi) / self.step
        i = np.minimum(a.astype(np.int64), self.n - 2)
        f = a - i
        j = node * self.n + i
        cl = self.cl[j] * (1 - f) + self.cl[j + 1] * f
        cd = self.cd[j] * (1 - f) + self.cd[j + 1] * f
        return cl, cd


def _induction(phi, cl, cd, sigma, lam_r, F_tip_arg, F_hub_arg):
    s, c = np.sin(phi), np.cos(phi)
    cn = cl * c + cd * s
    ct = cl * s - cd * c
    abs_s = np.maximum(np.abs(s), 1e-12)
    F = (
        (2 / np.pi) ** 2
        * np.arccos(np.clip(np.exp(-F_tip_arg / abs_s), 0, 1))
        * np.arccos(np.clip(np.exp(-F_hub_arg / abs_s), 0, 1))
    )
    F = np.maximum(F, 1e-9)
    k = sigma * cn / (4 * F * s * s)
    kp = sigma * ct / (4 * F * s * c)
    # momentum region, Buhl's high-induction correction above k = 2/3
    a_mom = k / (1 + k)
    g1 = 2 * F * k - (10 / 9 - F)
    g2 = np.maximum(2 * F * k - F * (4 / 3 - F), 0.0)
    g3 = 2 * F * k - (25 / 9 - 2 * F)
    g3s = np.where(np.abs(g3) < 1e-6, 1e-6, g3)
    a_buhl = np.where(
        np.abs(g3) < 1e-6, 1 - 1 / (2 * np.sqrt(np.maximum(g2, 1e-12))), (g1 - np.sqrt(g2)) / g3s
    )
    a = np.where(k <= 2 / 3, a_mom, a_buhl)
    # propeller-brake region (phi < 0)
    a_pb = np.where(k > 1, k / np.where(k > 1, k - 1, 1.0), 0.0)
    a = np.where(phi > 0, a, a_pb)
    return a, k, kp, s, c, cn, ct


def solve(
    rotor: Rotor, tsr: np.ndarray, pitch: np.ndarray, iterations: int = 48
) -> dict[str, np.ndarray]:
    """Cp, Ct, Cq on the grid tsr x pitch (pitch in rad), normalised by the tip radius.

    Returns arrays of shape (len(tsr), len(pitch)).
    """
    tsr = np.asarray(tsr, dtype=float)
    pitch = np.asarray(pitch, dtype=float)
    R = rotor.tip_radius
    inside = np.nonzero((rotor.r > rotor.hub_radius + 1e-3) & (rotor.r < R - 1e-3))[0]
    table = _PolarTable(rotor, inside)
    nn = inside.size
    r = rotor.r[inside]
    cone = np.cos(rotor.precone)
    B = rotor.n_blades
    shape = (tsr.size, pitch.size, nn)
    L, P, N = np.meshgrid(tsr, pitch, np.arange(nn), indexing="ij")
    L, P, N = L.ravel(), P.ravel(), N.ravel()
    rr = r[N]
    # unit free-stream speed: Vx = cos(precone), Vy = Omega * r * cos(precone)
    vx = cone
    vy = L / R * rr * cone
    lam_r = vy / vx
    sigma = B * rotor.chord[inside][N] / (2 * np.pi * rr)
    theta = rotor.twist[inside][N] + P
    f_tip = B / 2 * (R - rr) / rr
    f_hub = B / 2 * (rr - rotor.hub_radius) / rotor.hub_radius

    def residual(phi):
        cl, cd = table(phi - theta, N)
        a, k, kp, s, c, *_ = _induction(phi, cl, cd, sigma, lam_r, f_tip, f_hub)
        mom = s / np.where(np.abs(1 - a) < 1e-12, 1e-12, 1 - a) - c / lam_r * (1 - kp)
        brake = s * (1 - k) - c / lam_r * (1 - kp)
        return np.where(phi > 0, mom, brake)

    # brackets as in CCBlade: (0, pi/2], else (-pi/4, 0), else (pi/2, pi)
    lo = np.full(L.size, _EPS)
    hi = np.full(L.size, np.pi / 2)
    flo, fhi = residual(lo), residual(hi)
    bad = flo * fhi > 0
    if bad.any():
        lo2, hi2 = np.full(L.size, -np.pi / 4), np.full(L.size, -_EPS)
        f2 = residual(lo2) * residual(hi2) <= 0
        use2 = bad & f2
        use3 = bad & ~f2
        lo = np.where(use2, lo2, np.where(use3, np.pi / 2, lo))
        hi = np.where(use2, hi2, np.where(use3, np.pi - _EPS, hi))
        flo = residual(lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        fm = residual(mid)
        same = np.sign(fm) == np.sign(flo)
        lo = np.where(same, mid, lo)
        flo = np.where(same, fm, flo)
        hi = np.where(same, hi, mid)
    phi = 0.5 * (lo + hi)
    cl, cd = table(phi - theta, N)
    a, k, kp, s, c, cn, ct = _induction(phi, cl, cd, sigma, lam_r, f_tip, f_hub)
    ap = kp / np.where(np.abs(1 - kp) < 1e-12, 1e-12, 1 - kp)
    W2 = (vx * (1 - a)) ** 2 + (vy * (1 + ap)) ** 2
    chord = rotor.chord[inside][N]
    Np = (cn * 0.5 * rotor.rho * W2 * chord).reshape(shape)
    Tp = (ct * 0.5 * rotor.rho * W2 * chord).reshape(shape)
    # loads vanish at hub and tip; integrate along the blade by the trapezoidal rule
    rfull = np.r_[rotor.hub_radius, r, R]
    pad = ((0, 0), (0, 0), (1, 1))
    Np, Tp = np.pad(Np, pad), np.pad(Tp, pad)
    thrust = B * np.trapezoid(Np * cone, rfull, axis=-1)
    torque = B * np.trapezoid(Tp * rfull * cone, rfull, axis=-1)
    q = 0.5 * rotor.rho * np.pi * R**2  # dynamic pressure x area at unit wind speed
    ct_ = thrust / q
    cq = torque / (q * R)
    cp = cq * tsr[:, None]
    return {"tsr": tsr, "pitch": pitch, "cp": cp, "ct": ct_, "cq": cq}
