"""The shipped line table against MoorPy solved directly, its files, clamping and bad input."""

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from mooring_fmu.accuracy import ENVELOPE, envelope_poses, errors_vs_moorpy
from mooring_fmu.interp import LineTableInterpolator, table_interpolator
from mooring_fmu.line_table import LineTable
from mooring_fmu.lines import MooringSystem, line_data
from mooring_fmu.table import (
    DEFAULT_TABLE,
    GridSpec,
    export_most,
    load_table,
    pose_table,
    save_table,
)


@pytest.fixture(scope="module")
def shipped():
    return load_table(DEFAULT_TABLE)


@pytest.fixture(scope="module")
def moorpy(hex_spec):
    return MooringSystem(hex_spec)


def test_shipped_table_is_the_calibrated_hexagon(shipped, hex_spec):
    assert isinstance(shipped, LineTable)
    assert shipped.line_system["diameter_scale"] == pytest.approx(hex_spec.diameter_scale, 1e-9)
    np.testing.assert_allclose(shipped.fairleads, hex_spec.fairleads(), atol=1e-12)
    np.testing.assert_allclose(shipped.anchors, hex_spec.anchors(), atol=1e-12)


def test_200_random_envelope_poses_within_2_percent_of_moorpy(shipped, hex_spec):
    """Measured: max 0.03 % (Fz), RMS 0.01 % of the range; the former 13x13x5x7x7x7 pose
    table erred 1.0-4.0 % (max) there."""
    worst, rms, clamped = errors_vs_moorpy(table_interpolator(shipped), hex_spec, envelope_poses())
    assert clamped == 0
    assert worst.max() <= 0.02, worst
    assert rms.max() <= 0.005, rms


def test_pull_at_rest_is_the_design_target(shipped):
    values, clamped = table_interpolator(shipped)(np.zeros(6))
    target = line_data()["hexagon"]["mooring_target_N"]
    assert not clamped
    assert -values[2] == pytest.approx(target, rel=1e-6)
    np.testing.assert_allclose(values[[0, 1, 3, 4, 5]], 0.0, atol=1e-9 * target)


@pytest.mark.parametrize("surge", [0.0, 4.5])  # at rest and at the baseline's mean surge
def test_stiffness_matches_moorpys_stiffness_matrix(shipped, moorpy, surge):
    """Diagonal of -dF/dpose by central differences of the table against MoorPy's analytic
    6x6 stiffness (Body.getStiffnessA) at the same pose, within 2 %."""
    interp = table_interpolator(shipped)
    pose = np.array([surge, 0, 0, 0, 0, 0])
    moorpy.solve(pose)
    K = moorpy.body.getStiffnessA(lines_only=True, all_DOFs=True)
    for j, h in enumerate((0.1, 0.1, 0.1, 1e-3, 1e-3, 1e-3)):
        e = np.zeros(6)
        e[j] = h
        k = -(interp(pose + e)[0][j] - interp(pose - e)[0][j]) / (2 * h)
        assert k == pytest.approx(K[j, j], rel=0.02), (j, k, K[j, j])


def test_outside_the_table_clamps_and_says_so(shipped):
    interp = table_interpolator(shipped)
    far, clamped = interp([200.0, 0, 0, 0, 0, 0])
    assert clamped and np.all(np.isfinite(far))
    farther, _ = interp([300.0, 0, 0, 0, 0, 0])
    # the lee line and the two others sit at the table edges: the load stops growing
    assert np.abs(farther - far).max() < 0.5 * np.abs(far).max()
    assert interp(ENVELOPE)[1] is False
    assert "span" in interp.range_text()


def test_file_round_trip_scaling_and_most_export(shipped, tmp_path):
    t = load_table(save_table(shipped, tmp_path / "lines.h5"))
    np.testing.assert_array_equal(t.hf, shipped.hf)
    np.testing.assert_array_equal(t.span, shipped.span)
    assert t.line_system == shipped.line_system
    pose = [3.0, -2.0, 1.0, 0.05, -0.02, 0.1]
    a, b = (
        LineTableInterpolator(shipped)(pose)[0],
        LineTableInterpolator(shipped.scaled(1.3))(pose)[0],
    )
    np.testing.assert_allclose(b, 1.3 * a, rtol=1e-12)
    grid = GridSpec((10.0, 10.0, 2.0, 0.1, 0.1, 0.1), (3, 3, 2, 2, 2, 3))
    m = load_table(export_most(pose_table(shipped, grid), tmp_path / "t.mat"))
    node = (2, 0, 1, 0, 1, 2)
    want = LineTableInterpolator(shipped)([m.breakpoints[i][j] for i, j in enumerate(node)])[0]
    np.testing.assert_allclose(m.loads[node], want[:6], rtol=1e-12)
    np.testing.assert_allclose(m.tensions[node], want[6:], rtol=1e-12)


def test_bad_line_tables_are_named(shipped):
    args = dict(span=shipped.span, height=shipped.height, hf=shipped.hf, vf=shipped.vf,
                fairleads=shipped.fairleads, anchors=shipped.anchors)  # fmt: skip
    with pytest.raises(HexsimInputError, match="span"):
        LineTable(**{**args, "span": shipped.span**1.01})
    with pytest.raises(HexsimInputError, match="vf"):
        LineTable(**{**args, "vf": shipped.vf[:-1]})
    with pytest.raises(HexsimInputError, match="anchors"):
        LineTable(**{**args, "anchors": shipped.anchors[:2]})
