"""Frames and rigid-body kinematics, as fixed in the interface contract.

Global frame: origin at the platform centre on the still-water level at rest, z up, x surge.
Pose (x, y, z, roll, pitch, yaw); R = Rz(yaw) @ Ry(pitch) @ Rx(roll) maps body to global.
Loads are 6-vectors (Fx, Fy, Fz, Mx, My, Mz) in the global frame about a stated point.
Angles are radians everywhere inside; ``deg``/``rad`` convert only at the edges.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def rad(degrees: ArrayLike) -> Array | float:
    """Degrees to radians (for scenario files, reports, plots)."""
    return np.deg2rad(degrees)


def deg(radians: ArrayLike) -> Array | float:
    """Radians to degrees (for scenario files, reports, plots)."""
    return np.rad2deg(radians)


def rot_x(a: float) -> Array:
    """Rotation matrix about x by angle ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> Array:
    """Rotation matrix about y by angle ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> Array:
    """Rotation matrix about z by angle ``a`` [rad]."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_matrix(roll: float, pitch: float, yaw: float) -> Array:
    """Body-to-global rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)


def euler_from_matrix(R: ArrayLike) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of R = Rz(yaw) Ry(pitch) Rx(roll); pitch in [-pi/2, pi/2]."""
    R = np.asarray(R, dtype=float)
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    roll = float(np.arctan2(R[2, 1], R[2, 2]))
    yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    return roll, pitch, yaw


def rotation_about_axis(axis: ArrayLike, angle: float) -> Array:
    """Rotation matrix by ``angle`` about the unit vector ``axis`` (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    k = k / np.linalg.norm(k)
    K = skew(k)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def skew(v: ArrayLike) -> Array:
    """Cross-product matrix: skew(a) @ b == a x b."""
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def euler_rates_to_omega(roll: float, pitch: float, yaw: float) -> Array:
    """Matrix T with omega_global = T @ (roll_rate, pitch_rate, yaw_rate) for Rz Ry Rx."""
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    # omega = yaw_dot * ez + pitch_dot * Rz ey + roll_dot * Rz Ry ex
    return np.array(
        [
            [cy * cp, -sy, 0.0],
            [sy * cp, cy, 0.0],
            [-sp, 0.0, 1.0],
        ]
    )


def transfer_load(load: ArrayLike, from_point: ArrayLike, to_point: ArrayLike) -> Array:
    """Move a 6-vector load (F, M about ``from_point``) to act about ``to_point``.

    Same force; moment M_to = M_from + (from_point - to_point) x F. All in the global frame.
    """
    q = np.asarray(load, dtype=float)
    r = np.asarray(from_point, dtype=float) - np.asarray(to_point, dtype=float)
    out = q.copy()
    out[3:6] = q[3:6] + np.cross(r, q[0:3])
    return out


def force_at_point(force: ArrayLike, point: ArrayLike, ref: ArrayLike) -> Array:
    """6-vector about ``ref`` of a pure force applied at ``point`` (global frame)."""
    return transfer_load(np.r_[np.asarray(force, dtype=float), 0.0, 0.0, 0.0], point, ref)


def point_velocity(v_ref: ArrayLike, omega: ArrayLike, r: ArrayLike) -> Array:
    """Velocity of a point at offset ``r`` (global) from a reference moving with v_ref, omega."""
    return np.asarray(v_ref, dtype=float) + np.cross(omega, r)


def point_acceleration(a_ref: ArrayLike, alpha: ArrayLike, omega: ArrayLike, r: ArrayLike) -> Array:
    """Acceleration of a point at offset ``r``: a + alpha x r + omega x (omega x r)."""
    omega = np.asarray(omega, dtype=float)
    return np.asarray(a_ref, dtype=float) + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))


def body_point_global(pose: ArrayLike, r_body: ArrayLike) -> Array:
    """Global position of a point fixed in the platform at ``r_body`` (body frame, at rest)."""
    p = np.asarray(pose, dtype=float)
    return p[0:3] + rotation_matrix(p[3], p[4], p[5]) @ np.asarray(r_body, dtype=float)
