"""The MoorPy line systems: OC4 figures on the OC4 semi, calibration on the hexagon."""

import numpy as np
import pytest
from scipy.optimize import brentq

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


def _elastic_catenary_pull(span: float, height: float) -> float:
    """Vertical pull of one line at its fairlead, written apart from MoorPy: an elastic catenary
    resting on the seabed (Irvine's equations), seabed friction cb = 1 on the part on the bottom.
    Unknowns: horizontal tension H and suspended length L_s, V = w L_s."""
    line = line_data()["line"]
    L, EA = line["unstretched_length_m"], line["axial_stiffness_N"]
    w = (line["mass_per_length_kg_m"] - 1025.0 * np.pi / 4 * line["diameter_m"] ** 2) * 9.81

    def span_of(H: float) -> tuple[float, float]:
        def rise(ls):
            return H / w * (np.sqrt(1 + (w * ls / H) ** 2) - 1) + w * ls**2 / (2 * EA) - height

        ls = brentq(rise, 1e-6, L)
        lb = L - ls  # on the seabed: tension falls from H by friction w per metre (cb = 1)
        x_bed = lb + (H**2 / (2 * EA * w) if w * lb >= H else (H * lb - w * lb**2 / 2) / EA)
        return H / w * np.arcsinh(w * ls / H) + H * ls / EA + x_bed, w * ls

    H = brentq(lambda H: span_of(H)[0] - span, 1e3, 1e6)
    return span_of(H)[1]


def test_oc4_vertical_pull_at_rest_against_an_elastic_catenary():
    site = line_data()["site"]
    span = site["anchor_radius_m"] - REF["fairlead_radius_m"]
    height = -site["anchor_z_m"] + REF["fairlead_z_m"]
    pull = vertical_pull_at_rest(oc4_semi_spec())
    assert pull == pytest.approx(3 * _elastic_catenary_pull(span, height), rel=2e-3)  # 1.894e6


@pytest.mark.xfail(
    strict=True,
    reason="MoorPy and a hand-written elastic catenary agree on 1.894e6 N on the published OC4 "
    "geometry, 3.0 % above the published 1.839e6 N (MAP in OpenFAST's model): the pull changes by "
    "40 kN per metre of anchor-to-fairlead span, so a 1.4 m (0.17 %) shorter modelled span would "
    "give it; the published figure's model geometry is not given more precisely",
)
def test_oc4_vertical_pull_at_rest_is_the_published_figure():
    pull = vertical_pull_at_rest(oc4_semi_spec())
    assert pull == pytest.approx(REF["vertical_pull_at_rest_N"], rel=0.01)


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
