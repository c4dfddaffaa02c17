"""The paper's PTO damping K_p,opt from a hydro database (formula and projection checks)."""

from __future__ import annotations

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from hydro_fmu.database import HydroDatabase
from hydro_fmu.timedomain import pto_tuning
from hydro_fmu.timedomain.kinematics import hinge_axes_from_normals

AZ = np.radians([180.0, 300.0, 60.0])
NORMALS = np.array([[np.cos(a), np.sin(a), 0.0] for a in AZ])
AXES = hinge_axes_from_normals(NORMALS)
HINGES = 24.88 * NORMALS + [0.0, 0.0, -16.62]


def _db(a_rot: float, b_rot: float, inertia: float, k_hs: float) -> HydroDatabase:
    """Each flap: isotropic rotation blocks (so any hinge axis sees a_rot, b_rot, inertia), plus
    large translation terms that the hinge projection must not pick up."""
    w = np.linspace(0.2, 2.0, 10)
    n = 24
    a = np.zeros((len(w), n, n))
    b = np.zeros((len(w), n, n))
    m = np.zeros((4, 6, 6))
    k24 = np.zeros((n, n))
    for f in range(1, 4):
        r = slice(6 * f + 3, 6 * f + 6)
        a[:, r, r] = np.eye(3) * a_rot * (1 + 0.1 * w)[:, None, None]
        b[:, r, r] = np.eye(3) * b_rot * w[:, None, None]
        a[:, 6 * f, 6 * f] = 1e12  # surge: irrelevant for the hinge rotation
        m[f, 3:6, 3:6] = np.eye(3) * inertia
        m[f, 0:3, 0:3] = np.eye(3) * 1e12
        k24[r, r] = np.eye(3) * k_hs
    gs = np.zeros((9, 9))
    gs[6:9, 6:9] = np.diag([k_hs, k_hs, k_hs])
    return HydroDatabase(
        omega=w,
        headings=np.zeros(1),
        added_mass=a,
        radiation_damping=b,
        excitation=np.zeros((len(w), 1, n), complex),
        froude_krylov=np.zeros((len(w), 1, n), complex),
        added_mass_inf=a[-1],
        irf_time=np.zeros(1),
        irf=np.zeros((1, n, n)),
        hydrostatic_stiffness=k24,
        reference_points=np.vstack([[0, 0, 0], HINGES]),
        hinge_axes=AXES,
        mass_matrices=m,
        generalized_stiffness=gs,
    )


def test_kp_opt_formula():
    a_rot, b_rot, inertia, k_hs = 6e8, 2e8, 5e7, 1.6e8
    db = _db(a_rot, b_rot, inertia, k_hs)
    period = 8.0
    w = 2 * np.pi / period
    a = np.interp(w, db.omega, a_rot * (1 + 0.1 * db.omega))
    b = np.interp(w, db.omega, b_rot * db.omega)
    expected = np.sqrt(b**2 + (k_hs / w - w * (inertia + a)) ** 2)
    np.testing.assert_allclose(
        pto_tuning.optimal_pto_damping(db, period), [expected] * 3, rtol=1e-12
    )


def test_kp_opt_with_pto_stiffness_maximises_single_dof_power():
    """With a PTO spring K_pto the optimum is the damping that maximises the single-DOF power
    1/2 B_p w^2 |F / Z(B_p)|^2, Z = K_hs + K_pto - w^2 (I + A) + i w (B + B_p): found by a scan."""
    a_rot, b_rot, inertia, k_hs = 6e8, 2e8, 5e7, 1.6e8
    db = _db(a_rot, b_rot, inertia, k_hs)
    period, k_pto = 9.0, np.array([0.0, 2e8, -5e7])
    w = 2 * np.pi / period
    a = np.interp(w, db.omega, a_rot * (1 + 0.1 * db.omega))
    b = np.interp(w, db.omega, b_rot * db.omega)
    bp = np.linspace(1e6, 2e9, 400_001)
    got = pto_tuning.optimal_pto_damping(db, period, pto_stiffness=k_pto)
    for i, k in enumerate(k_pto):
        power = bp * w**2 / np.abs(k_hs + k - w**2 * (inertia + a) + 1j * w * (b + bp)) ** 2
        assert abs(got[i] - bp[np.argmax(power)]) <= 2 * (bp[1] - bp[0])


def test_kp_opt_equals_damping_at_the_natural_period():
    db = _db(6e8, 2e8, 5e7, 1.6e8)
    t_n = pto_tuning.natural_period(db, 1)
    w = 2 * np.pi / t_n
    # K_hs = w^2 (I + A(w)) there, so K_p,opt = B(w)
    b = np.interp(w, db.omega, 2e8 * db.omega)
    np.testing.assert_allclose(pto_tuning.optimal_pto_damping(db, t_n, flaps=(2,)), [b], rtol=1e-3)


def test_hinge_properties_use_the_hinge_axis_and_fallback_stiffness():
    db = _db(6e8, 2e8, 5e7, 1.6e8)
    p = pto_tuning.flap_hinge_properties(db, 3)
    assert p["inertia"] == pytest.approx(5e7)
    assert p["stiffness"] == pytest.approx(1.6e8)
    db.generalized_stiffness = np.zeros((9, 9))  # falls back on capytaine's per-body matrix
    assert pto_tuning.flap_hinge_properties(db, 3)["stiffness"] == pytest.approx(1.6e8)


def test_bad_inputs():
    db = _db(6e8, 2e8, 5e7, 1.6e8)
    with pytest.raises(HexsimInputError, match="period"):
        pto_tuning.optimal_pto_damping(db, 100.0)
    with pytest.raises(HexsimInputError, match="period"):
        pto_tuning.optimal_pto_damping(db, -1.0)
    with pytest.raises(HexsimInputError, match="flap"):
        pto_tuning.optimal_pto_damping(db, 8.0, flaps=(4,))
