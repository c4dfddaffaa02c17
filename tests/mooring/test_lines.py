"""The MoorPy line systems: OC4 figures on the OC4 semi, calibration on the hexagon."""

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from hexsim_common.frames import rotation_matrix
from mooring_fmu.lines import (
    MooringSystem,
    calibrate_diameter_scale,
    hexagon_spec,
    line_data,
    oc4_semi_spec,
    stiffness_matrix,
    vertical_pull_at_rest,
)

REF = line_data()["oc4_semi"]


def test_oc4_vertical_pull_at_rest_in_published_range():
    lo, hi = REF["vertical_pull_range_N"]
    pull = vertical_pull_at_rest(oc4_semi_spec())
    assert lo <= pull <= hi, pull  # 1.894e6 N measured


def test_oc4_surge_stiffness_matches_published_within_5_percent():
    K = stiffness_matrix(oc4_semi_spec())
    assert K[0, 0] == pytest.approx(REF["surge_stiffness_N_m"], rel=0.05)  # 7.09e4 vs 7.08e4
    assert K[1, 1] == pytest.approx(K[0, 0], rel=1e-3)  # three-fold symmetry: isotropic


def test_calibrated_hexagon_pull_equals_target_within_1_percent():
    target = line_data()["hexagon"]["mooring_target_N"]
    s = calibrate_diameter_scale(target)
    assert vertical_pull_at_rest(hexagon_spec(s)) == pytest.approx(target, rel=0.01)
    # weight, buoyancy and EA all scale with s^2: the catenary shape is unchanged, so the pull
    # scales with s^2 exactly -- an analytic check of the solve
    assert s == pytest.approx(np.sqrt(target / vertical_pull_at_rest(hexagon_spec(1.0))), rel=1e-4)


def test_hexagon_fairleads_on_pontoon_outer_face():
    f = hexagon_spec().fairleads()
    r = np.hypot(f[:, 0], f[:, 1])
    np.testing.assert_allclose(r, 28.73 * np.sqrt(3) / 2 + 1.0)
    np.testing.assert_allclose(f[:, 2], -19.5)


def test_loads_are_global_about_the_moving_reference_point():
    """Independent sum over fairleads: F = sum f_i, M = sum (R r_i) x f_i, r_i body-frame."""
    spec = hexagon_spec(0.62)
    ms = MooringSystem(spec)
    pose = np.array([12.0, -7.0, 2.0, 0.05, -0.08, 0.2])
    f6, tens = ms.solve(pose)
    R = rotation_matrix(*pose[3:])
    F = np.zeros(3)
    M = np.zeros(3)
    for line, r_body in zip(ms.system.lineList, spec.fairleads(), strict=True):
        fB = np.asarray(line.fB)  # MoorPy: the pull of the line on the point at its end B
        F += fB
        M += np.cross(R @ r_body, fB)
        # the fairlead lies where the rotation convention says it does
        np.testing.assert_allclose(line.rB, R @ r_body + pose[:3], atol=1e-9)
    np.testing.assert_allclose(f6[:3], F, rtol=1e-9)
    np.testing.assert_allclose(f6[3:], M, rtol=1e-9, atol=1e-3)
    np.testing.assert_allclose(tens, [np.linalg.norm(line.fB) for line in ms.system.lineList])


def test_bad_pose_is_named():
    ms = MooringSystem(oc4_semi_spec())
    with pytest.raises(HexsimInputError, match=r"pose\[2\]"):
        ms.solve([0, 0, np.nan, 0, 0, 0])
