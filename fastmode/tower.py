"""Tower-base loads: the turbine FMU's section (RNA + tower point masses, aero loads on the RNA),
its mean at the mean pose, and its small-signal part as linear maps of the platform motion.

Body frame, small motion about the mean: with a_x, a_y the reference point's accelerations,
alpha the angular accelerations, theta the rotations, m_i, z_i the RNA and tower masses and
heights above the SWL, d_i = z_i - z_base, J_t = m_t L^2 / 12 and (r_x, r_z) the hub from the
tower base, n the shaft axis:

    M_y = sum m_i d_i (a_x + alpha_y z_i - g theta_y) + J_t alpha_y - (r_z n_x - r_x n_z) T
    M_x = -sum m_i d_i (a_y - alpha_x z_i + g theta_x) + J_t alpha_x - n_x Q_s
    F_z = sum m_i (g + a_z) - n_z T,      sigma = F_z / A + |M| / W  (compression side)

with |M| = hypot(M_x, M_y) linearised about its mean, as the FMU's von Mises stress without
its (small) shear part in the fluctuation.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from turbine_fmu.spec import TurbineSpec

Array = NDArray[np.float64]
G = 9.81


def _points(spec: TurbineSpec):
    zb = spec.tower_base
    return ((spec.rna_mass, spec.rna_cog, spec.rna_cog - zb),
            (spec.tower_mass, spec.tower_cog, spec.tower_cog - zb))  # fmt: skip


def section(spec: TurbineSpec) -> dict[str, float]:
    """Area, section modulus and polar moment of the base section."""
    return spec.tower_section(spec.tower_base_diameter, spec.tower_base_thickness)


def mean_loads(spec: TurbineSpec, pose: Array, thrust: float, q_shaft: float) -> dict[str, float]:
    """Static tower-base loads and von Mises stress at ``pose`` (the FMU's formulas)."""
    roll, pitch = float(pose[3]), float(pose[4])
    gx, gy, gz = (
        G * math.sin(pitch),
        -G * math.cos(pitch) * math.sin(roll),
        -G * math.cos(pitch) * math.cos(roll),
    )
    fx = fy = fz = mx = my = 0.0
    for m, _, d in _points(spec):
        ex, ey, ez = -m * gx, -m * gy, -m * gz
        fx, fy, fz = fx + ex, fy + ey, fz + ez
        mx -= d * ey
        my += d * ex
    sb, hb = spec.shaft_axis_body, spec.hub_body
    rx, ry, rz = hb[0], hb[1], hb[2] - spec.tower_base
    tx, ty, tz = (thrust * s for s in sb)
    fx, fy, fz = fx - tx, fy - ty, fz - tz
    mx -= ry * tz - rz * ty + q_shaft * sb[0]
    my -= rz * tx - rx * tz + q_shaft * sb[1]
    mz = -(rx * ty - ry * tx + q_shaft * sb[2])
    sec = section(spec)
    bend = math.hypot(mx, my)
    sig = max(
        abs(fz / sec["area"] + bend / sec["modulus"]), abs(fz / sec["area"] - bend / sec["modulus"])
    )
    tau = (
        2 * math.hypot(fx, fy) / sec["area"] + abs(mz) * spec.tower_base_diameter / 2 / sec["polar"]
    )
    return {"mx": mx, "my": my, "fz": fz, "moment": bend, "stress": math.sqrt(sig**2 + 3 * tau**2)}


def linear_maps(spec: TurbineSpec, omega: Array):
    """Per frequency, (M_y, M_x, F_z) per unit X (nw, 9) and per unit thrust / shaft torque."""
    w2 = np.asarray(omega, dtype=float) ** 2
    nw = len(w2)
    my, mx, fz = (np.zeros((nw, 9)) for _ in range(3))
    jt = spec.tower_mass * (spec.tower_top - spec.tower_base) ** 2 / 12
    for m, z, d in _points(spec):
        my[:, 0] += m * d * (-w2)
        my[:, 4] += m * d * (-w2 * z - G)
        mx[:, 1] += -m * d * (-w2)
        mx[:, 3] += -m * d * (w2 * z + G)
        fz[:, 2] += m * (-w2)
    my[:, 4] += jt * (-w2)
    mx[:, 3] += jt * (-w2)
    sb, hb = spec.shaft_axis_body, spec.hub_body
    rx, rz = hb[0], hb[2] - spec.tower_base
    per_thrust = {"my": -(rz * sb[0] - rx * sb[2]), "mx": 0.0, "fz": -sb[2]}
    per_shaft = {"my": 0.0, "mx": -sb[0], "fz": 0.0}
    return {"my": my, "mx": mx, "fz": fz}, per_thrust, per_shaft
