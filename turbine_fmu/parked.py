"""Loads of a parked or idling rotor (blades pitched towards feather) and of the tower in the wind.

Rotor: blade elements without induction (a feathered, slowly turning rotor is lightly loaded, so
the momentum balance the BEM tables rest on does not apply and the induced velocities are small):
each element sees the free wind along the shaft and the tangential speed Omega r, at the inflow
angle phi = atan2(V, Omega r) from the rotor plane and the angle of attack phi - (twist + pitch);
the normal and tangential force per length are 0.5 rho W^2 c (Cl cos phi + Cd sin phi) and
0.5 rho W^2 c (Cl sin phi - Cd cos phi) with the AeroDyn polars over the full +-180 deg. Thrust
and torque coefficients Ct = T / (0.5 rho A V^2), Cq = Q / (0.5 rho A R V^2) over tip-speed ratio
0..4 and pitch 30..90 deg are generated once (``python -m turbine_fmu.parked``) into
``data/Cq_Ct.NREL5MW.parked.hexsim.txt`` (ROSCO layout, its Cp rows = lambda Cq).

Tower: a cylinder in cross flow, drag 0.5 rho Cd D(z) U^2 per unit height (AeroDyn's tower
aerodynamics, NREL 5 MW ``TwrCd`` = 1.0), linear taper, uniform wind: force and centre of pressure
in closed form (:func:`tower_drag_area`).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from turbine_fmu.tables import DATA, PerformanceTables, RotorTables, read_tables, write_tables

PARKED_TABLES = DATA / "Cq_Ct.NREL5MW.parked.hexsim.txt"
TSR_GRID = np.arange(0.0, 4.0001, 0.1)
PITCH_GRID_DEG = np.arange(30.0, 90.0001, 1.0)


def parked_tables(
    aerodyn: str | Path | None = None,
    hub_radius: float = 1.5,
    tsr: np.ndarray = TSR_GRID,
    pitch_deg: np.ndarray = PITCH_GRID_DEG,
) -> PerformanceTables:
    """Ct and Cq of the rotor without induction on the grid (see the module docstring)."""
    from turbine_fmu.aerodyn_io import read_aerodyn
    from turbine_fmu.bem import Rotor, _PolarTable
    from turbine_fmu.make_tables import NREL5MW_AERODYN

    blade, polars = read_aerodyn(aerodyn or NREL5MW_AERODYN)
    rotor = Rotor.from_blade(blade, polars, hub_radius)
    R = rotor.tip_radius
    nodes = np.arange(rotor.r.size)
    table = _PolarTable(rotor, nodes)
    lam = np.asarray(tsr, float)[:, None, None]
    beta = np.radians(np.asarray(pitch_deg, float))[None, :, None]
    r = rotor.r[None, None, :]
    vy = lam * r / R  # tangential speed / V
    phi = np.arctan2(1.0, vy)
    alpha = phi - (rotor.twist[None, None, :] + beta)
    shape = np.broadcast_shapes(alpha.shape)
    node = np.broadcast_to(nodes[None, None, :], shape)
    cl, cd = table(alpha.ravel(), node.ravel())
    cl, cd = cl.reshape(shape), cd.reshape(shape)
    w2 = 1.0 + vy**2
    fn = 0.5 * rotor.rho * w2 * rotor.chord * (cl * np.cos(phi) + cd * np.sin(phi))
    ft = 0.5 * rotor.rho * w2 * rotor.chord * (cl * np.sin(phi) - cd * np.cos(phi))
    rr = rotor.r
    thrust = rotor.n_blades * np.trapezoid(fn, rr, axis=-1)
    torque = rotor.n_blades * np.trapezoid(ft * rr, rr, axis=-1)
    q = 0.5 * rotor.rho * np.pi * R**2
    ct, cq = thrust / q, torque / (q * R)
    tsr = np.asarray(tsr, float)
    return PerformanceTables(tsr, np.radians(pitch_deg), cq * tsr[:, None], ct, cq)


class ParkedRotor:
    """Scalar look-up of (Cq, Ct) of the parked/idling rotor at tip-speed ratio and pitch [rad]."""

    def __init__(self, path: str | Path = PARKED_TABLES):
        t = read_tables(path)
        self._tab = RotorTables(PerformanceTables(t.tsr, t.pitch, t.cq, t.ct, t.cq))
        self.min_pitch = float(t.pitch[0])

    def lookup(self, tsr: float, pitch: float) -> tuple[float, float]:
        """(Cq, Ct); pitch below the table's 30 deg is clamped (use the BEM tables there)."""
        return self._tab.lookup(tsr, pitch)


def tower_drag_area(d_base: float, d_top: float, length: float) -> tuple[float, float]:
    """Projected area int D dz of a linearly tapered tower [m^2] and the height of its centre of
    pressure above the tower base, int z D dz / int D dz [m] (uniform wind)."""
    area = 0.5 * (d_base + d_top) * length
    moment = length**2 * (d_base / 6.0 + d_top / 3.0)
    return area, moment / area


def main(argv: list[str] | None = None) -> int:
    out = Path((argv or sys.argv[1:] or [str(PARKED_TABLES)])[0])
    t = parked_tables()
    write_tables(out, t, title="NREL-5MW parked/idling rotor, no induction")
    j = int(np.argmin(np.abs(t.pitch - np.radians(90.0))))
    print(f"wrote {out}: Ct {t.ct[0, j]:.4f}, Cq {t.cq[0, j]:.5f} at rest, pitch 90 deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
