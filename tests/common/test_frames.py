"""Frames and kinematics against independent references (scipy Rotation, finite differences)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from hexsim_common import frames

angles = st.floats(-1.4, 1.4)


@given(angles, angles, angles)
@settings(max_examples=50, deadline=None)
def test_rotation_matches_scipy_extrinsic_xyz(roll, pitch, yaw):
    # Rz(yaw) Ry(pitch) Rx(roll) is scipy's extrinsic "xyz" sequence
    ref = Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix()
    np.testing.assert_allclose(frames.rotation_matrix(roll, pitch, yaw), ref, atol=1e-12)
    np.testing.assert_allclose(frames.euler_from_matrix(ref), [roll, pitch, yaw], atol=1e-9)


def test_positive_pitch_tips_tower_top_to_plus_x():
    top = frames.rotation_matrix(0.0, np.radians(5), 0.0) @ np.array([0.0, 0.0, 90.0])
    assert top[0] > 7.8  # 90 sin 5 deg = 7.84 m


@given(angles, angles, angles, st.tuples(angles, angles, angles))
@settings(max_examples=30, deadline=None)
def test_euler_rates_to_omega_by_finite_difference(roll, pitch, yaw, rates):
    rates = np.array(rates)
    e = np.array([roll, pitch, yaw])
    h = 1e-6
    R0 = frames.rotation_matrix(*(e - h * rates))
    R1 = frames.rotation_matrix(*(e + h * rates))
    Rdot = (R1 - R0) / (2 * h)
    W = Rdot @ frames.rotation_matrix(*e).T  # skew(omega) in the global frame
    omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(frames.euler_rates_to_omega(*e) @ rates, omega, atol=1e-6)


def test_transfer_load_conserves_power_and_moment():
    rng = np.random.default_rng(1)
    load = rng.normal(size=6)
    a, b = rng.normal(size=3), rng.normal(size=3)
    moved = frames.transfer_load(load, a, b)
    # a pure force at point a: its moment about b equals (a - b) x F
    f = frames.force_at_point(load[:3], a, b)
    np.testing.assert_allclose(f[3:], np.cross(a - b, load[:3]))
    # virtual power is frame-independent: F.v_b + M.w == F.v_a + M_a.w for a rigid motion
    v_b, w = rng.normal(size=3), rng.normal(size=3)
    v_a = frames.point_velocity(v_b, w, a - b)
    p_a = load[:3] @ v_a + load[3:] @ w
    p_b = moved[:3] @ v_b + moved[3:] @ w
    assert abs(p_a - p_b) < 1e-12
    np.testing.assert_allclose(frames.transfer_load(moved, b, a), load, atol=1e-12)


def test_rotation_about_axis_matches_scipy():
    axis = np.array([1.0, 2.0, -0.5])
    ref = Rotation.from_rotvec(0.7 * axis / np.linalg.norm(axis)).as_matrix()
    np.testing.assert_allclose(frames.rotation_about_axis(axis, 0.7), ref, atol=1e-12)


def test_point_acceleration_centripetal():
    a = frames.point_acceleration([0, 0, 0], [0, 0, 0], [0, 0, 2.0], [3.0, 0, 0])
    np.testing.assert_allclose(a, [-12.0, 0, 0])  # -omega^2 r
