"""The shipped database's mass-dependent parts (hydro_fmu.bem.mass_update): reproducible from the
design, and the stiffness change between two wall thicknesses is gravity's alone."""

from __future__ import annotations

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from hydro_fmu.bem.mass_update import database_design, update_masses
from hydro_fmu.design.mass import allocate
from hydro_fmu.design.platform import baseline
from hydro_fmu.io import bemio

pytestmark = pytest.mark.skipif(
    not bemio.BASELINE_FILE.exists(), reason="baseline hydro database not generated"
)


@pytest.fixture(scope="module")
def db():
    return bemio.load_baseline()


@pytest.fixture(scope="module")
def thin(db):
    return update_masses(db, baseline().with_walls(0.02))


@pytest.mark.regression
def test_shipped_database_has_the_baseline_masses(db):
    """The shipped database's design is the packaged baseline (3 cm walls) and its mass matrices
    are the allocation's: ``hexsim hydro-db --update-masses`` on it changes no mass or stiffness,
    and a second update no cache key (the shipped file, solved before the tool, keeps its own:
    rewriting it would move its BEM coefficients by 1e-15 relative and the baseline run by up
    to 2e-4 of a range, through the controller's switching)."""
    d = database_design(db)
    assert d == baseline() and (d.wall_platform, d.wall_flap) == (0.03, 0.03)
    np.testing.assert_allclose(db.mass_matrices, allocate(d).mass_matrices(), rtol=1e-12)
    again = update_masses(db, d)
    for k in ("mass_matrices", "hydrostatic_stiffness", "generalized_stiffness"):
        np.testing.assert_allclose(getattr(again, k), getattr(db, k), rtol=1e-12, atol=1e-6)
    assert update_masses(again, d).attrs["cache_key"] == again.attrs["cache_key"]
    assert db.centers_of_gravity()[0, 2] == pytest.approx(allocate(d).cog[0, 2], abs=1e-9)


@pytest.mark.independent
def test_walls_change_the_stiffness_by_gravity_alone(db, thin):
    """Same wetted surface, other masses: capytaine's per-body restoring about each reference
    point changes in roll and pitch by -g delta(m (z_G - z_ref)) only (buoyancy terms cancel);
    BEM coefficients are untouched; the hinge stiffness of flap 1 by the same amount."""
    new, old = allocate(baseline()), allocate(baseline().with_walls(0.02))

    def arm(mp, b: int, z_ref: float) -> float:  # m (z_G - z_ref) of body b
        return mp.mass[b] * (mp.cog[b, 2] - z_ref)

    dk = db.hydrostatic_stiffness - thin.hydrostatic_stiffness
    for b in range(4):
        z_ref = new.reference_points[b, 2]
        expect = -db.g * (arm(new, b, z_ref) - arm(old, b, z_ref))
        for k in (3, 4):
            assert dk[6 * b + k, 6 * b + k] == pytest.approx(expect, rel=1e-6)
    # everything else in capytaine's restoring stays (no heave or cross terms change here)
    mask = np.ones_like(dk, dtype=bool)
    for b in range(4):
        for k in (3, 4):
            mask[6 * b + k, 6 * b + k] = False
    assert np.abs(dk[mask]).max() < 1e-6 * np.abs(db.hydrostatic_stiffness).max()
    z_h = new.hinge_points[0, 2]  # a horizontal hinge: the gravity arm is z_G - z_h
    dc = db.generalized_stiffness[6, 6] - thin.generalized_stiffness[6, 6]
    assert dc == pytest.approx(-db.g * (arm(new, 1, z_h) - arm(old, 1, z_h)), rel=1e-6)
    for k in ("added_mass", "radiation_damping", "excitation", "irf"):
        assert getattr(thin, k) is getattr(db, k)


@pytest.mark.regression
def test_other_wetted_geometry_is_refused(db):
    with pytest.raises(HexsimInputError) as e:
        update_masses(db, baseline().replace(h_f=20.0))
    assert e.value.field == "flap.h_f" and "BEM must be solved again" in str(e.value)
