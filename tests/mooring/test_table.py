"""The 6-D pose table: generation, files, and interpolation against direct MoorPy solves (the
shipped line table: test_line_table.py)."""

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from hexsim_common.errors import HexsimInputError
from mooring_fmu.interp import TableInterpolator
from mooring_fmu.lines import MooringSystem, line_data
from mooring_fmu.table import (
    GridSpec,
    MooringTable,
    export_most,
    generate_table,
    import_most,
    load_table,
    save_table,
)


def _accuracy(table, spec, n=200, seed=0):
    """Max interpolation error of forces and moments at n random poses, relative to the largest
    force / moment magnitude in the table."""
    rng = np.random.default_rng(seed)
    lo, hi = table.bounds()
    interp = TableInterpolator(table)
    ms = MooringSystem(spec)
    err_f = err_m = 0.0
    for pose in rng.uniform(lo, hi, (n, 6)):
        got, clamped = interp(pose)
        assert not clamped
        ref, _ = ms.solve(pose)
        err_f = max(err_f, np.abs(got[:3] - ref[:3]).max())
        err_m = max(err_m, np.abs(got[3:6] - ref[3:]).max())
    return err_f / table.max_force(), err_m / table.max_moment()


def test_interpolation_vs_direct_moorpy_small_grid(small_table, hex_spec):
    ef, em = _accuracy(small_table, hex_spec)
    assert ef <= 0.02 and em <= 0.02, (ef, em)


def test_rest_pose_gives_calibrated_pull(small_table):
    values, _ = TableInterpolator(small_table)(np.zeros(6))
    target = line_data()["hexagon"]["mooring_target_N"]
    assert -values[2] == pytest.approx(target, rel=0.01)
    np.testing.assert_allclose(values[[0, 1, 3, 4, 5]], 0.0, atol=1e-3 * target)


def test_interpolator_matches_scipy_and_clamps():
    rng = np.random.default_rng(3)
    bps = [np.sort(rng.uniform(-1, 1, n)) for n in (4, 5, 3, 3, 4, 2)]
    table = MooringTable(bps, rng.normal(size=(4, 5, 3, 3, 4, 2, 6)))
    ref = RegularGridInterpolator(bps, table.loads)
    interp = TableInterpolator(table)
    lo, hi = table.bounds()
    for p in rng.uniform(lo, hi, (50, 6)):
        np.testing.assert_allclose(interp(p)[0], ref(p)[0], atol=1e-12)
    outside = hi + 0.5
    values, clamped = interp(outside)
    assert clamped
    np.testing.assert_allclose(values, ref(hi)[0], atol=1e-12)
    assert interp(hi)[1] is False  # the edge itself is inside


def test_parallel_equals_serial(hex_spec):
    grid = GridSpec(half_range=(5.0, 5.0, 1.0, 0.05, 0.05, 0.05), counts=(3, 3, 2, 2, 2, 2))
    a = generate_table(hex_spec, grid, workers=1)
    b = generate_table(hex_spec, grid, workers=2)
    # the catenary iterations start from the previous pose: equal within the solver tolerance
    np.testing.assert_allclose(b.loads, a.loads, rtol=0, atol=1e-4 * np.abs(a.loads).max())


def test_hdf5_and_most_round_trip(small_table, tmp_path):
    t = load_table(save_table(small_table, tmp_path / "t.h5"))
    for a, b in zip(t.breakpoints, small_table.breakpoints, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(t.loads, small_table.loads, rtol=1e-6)  # float32 storage
    np.testing.assert_allclose(t.tensions, small_table.tensions, rtol=1e-6)
    assert t.line_system["name"] == small_table.line_system["name"]
    m = import_most(export_most(small_table, tmp_path / "t.mat"))
    np.testing.assert_allclose(m.loads, small_table.loads)
    np.testing.assert_allclose(m.tensions, small_table.tensions)
    m2 = load_table(tmp_path / "t.mat")
    np.testing.assert_allclose(m2.breakpoints[5], small_table.breakpoints[5])


def test_most_import_struct_and_degrees(small_table, tmp_path):
    from scipy.io import savemat

    names = ("X", "Y", "Z", "RX", "RY", "RZ")
    s = {k: b for k, b in zip(names, small_table.breakpoints, strict=True)}
    for k in ("RX", "RY", "RZ"):
        s[k] = np.rad2deg(s[k])
    for i, k in enumerate(("FX", "FY", "FZ", "MX", "MY", "MZ")):
        s[k] = small_table.loads[..., i]
    savemat(tmp_path / "s.mat", {"moorLookup": s})
    m = import_most(tmp_path / "s.mat", angle_unit="deg")
    np.testing.assert_allclose(m.breakpoints[4], small_table.breakpoints[4])
    np.testing.assert_allclose(m.loads, small_table.loads)


def test_missing_and_corrupt_tables_are_named(tmp_path):
    with pytest.raises(HexsimInputError, match="table_file: no such file"):
        load_table(tmp_path / "nope.h5")
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not an hdf5 file")
    with pytest.raises(HexsimInputError, match="table_file: cannot read"):
        load_table(bad)
    badmat = tmp_path / "bad.mat"
    badmat.write_bytes(b"garbage")
    with pytest.raises(HexsimInputError, match="table_file"):
        load_table(badmat)


def test_bad_grid_and_table_shapes():
    with pytest.raises(HexsimInputError, match="counts.z"):
        GridSpec(counts=(3, 3, 1, 3, 3, 3))
    bps = [np.arange(2.0)] * 6
    with pytest.raises(HexsimInputError, match="loads"):
        MooringTable(bps, np.zeros((2,) * 6 + (5,)))
    with pytest.raises(HexsimInputError, match="breakpoints.x"):
        MooringTable([np.array([1.0, 0.0])] + bps[1:], np.zeros((2,) * 6 + (6,)))
