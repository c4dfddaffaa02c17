"""The paper's passive PTO damping of each flap, tuned to a wave period (its eq. for K_p,opt).

    K_p,opt(omega) = sqrt(B(omega)^2 + ((K_hs + K_pto) / omega - omega (I + A(omega)))^2),
    omega = 2 pi / T

for each flap about its own hinge: B and A are the database's 24x24 coefficients projected on the
flap's hinge rotation (the theta_i column of the virtual-work Jacobian at q = 0,
kinematics.body_jacobian, i.e. rotation of flap i about its hinge axis with the platform fixed),
linearly interpolated in omega; I the flap's moment of inertia about its hinge axis (its mass
matrix); K_hs its hinge restoring stiffness: C[theta_i, theta_i] of the exact hydrostatics
(database ``generalized_stiffness``; buoyancy minus weight moment derivative), or, when that is
absent, the hinge-axis projection of capytaine's per-body hydrostatic stiffness; K_pto the PTO's
own stiffness (0 by default, the paper's passive damper). As the paper
says, this is the single-DOF optimum, only approximate for the coupled floating system.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from hexsim_common.errors import HexsimInputError, check_positive
from hydro_fmu.database import HydroDatabase
from hydro_fmu.timedomain.kinematics import body_jacobian

Array = NDArray[np.float64]


def hinge_column(db: HydroDatabase, flap: int) -> Array:
    """24-vector of body motions per unit theta_i rate at q = 0 (flap 1..3)."""
    if flap not in (1, 2, 3):
        raise HexsimInputError("flap", f"must be 1, 2 or 3, got {flap}")
    J = body_jacobian(np.zeros(9), db.hinge_points, db.hinge_axes)
    return J[:, 5 + flap]


def flap_hinge_properties(db: HydroDatabase, flap: int) -> dict[str, float | Array]:
    """A(omega), B(omega) (arrays), I and K_hs of ``flap`` about its hinge."""
    v = hinge_column(db, flap)
    a = np.einsum("i,wij,j->w", v, db.added_mass, v)
    b = np.einsum("i,wij,j->w", v, db.radiation_damping, v)
    m24 = np.zeros((24, 24))
    for k in range(len(db.mass_matrices)):
        m24[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = db.mass_matrices[k]
    inertia = float(v @ m24 @ v)
    k_q = float(db.generalized_stiffness[5 + flap, 5 + flap])
    k_hs = k_q if k_q != 0.0 else float(v @ db.hydrostatic_stiffness @ v)
    return {"added_mass": a, "damping": b, "inertia": inertia, "stiffness": k_hs}


def optimal_pto_damping(
    db: HydroDatabase,
    period: float,
    flaps: Sequence[int] = (1, 2, 3),
    pto_stiffness: Sequence[float] | None = None,
) -> Array:
    """K_p,opt [N m s/rad] of each flap in ``flaps`` for regular waves of ``period`` [s], with
    the PTO stiffness [N m/rad] of flaps 1..3 (``pto_stiffness``, default 0) in the reactance."""
    check_positive("period", period)
    k_pto = np.zeros(3) if pto_stiffness is None else np.asarray(pto_stiffness, dtype=float)
    omega = 2.0 * np.pi / period
    if not (db.omega[0] <= omega <= db.omega[-1]):
        raise HexsimInputError(
            "period",
            f"{period:g} s (omega {omega:.3f} rad/s) is outside the database's "
            f"{db.omega[0]:.3f}..{db.omega[-1]:.3f} rad/s",
        )
    out = []
    for f in flaps:
        p = flap_hinge_properties(db, f)
        a = float(np.interp(omega, db.omega, p["added_mass"]))
        b = float(np.interp(omega, db.omega, p["damping"]))
        reactance = (p["stiffness"] + k_pto[f - 1]) / omega - omega * (p["inertia"] + a)
        out.append(np.hypot(b, reactance))
    return np.asarray(out)


def natural_period(db: HydroDatabase, flap: int) -> float:
    """Period at which K_hs = omega^2 (I + A(omega)) for the flap alone (NaN if none in range)."""
    p = flap_hinge_properties(db, flap)
    f = p["stiffness"] - db.omega**2 * (p["inertia"] + p["added_mass"])
    idx = np.nonzero(np.sign(f[:-1]) != np.sign(f[1:]))[0]
    if len(idx) == 0:
        return float("nan")
    from scipy.optimize import brentq

    i = idx[0]

    def residual(w: float) -> float:
        a = np.interp(w, db.omega, p["added_mass"])
        return p["stiffness"] - w**2 * (p["inertia"] + a)

    return float(2.0 * np.pi / brentq(residual, db.omega[i], db.omega[i + 1], xtol=1e-12))
