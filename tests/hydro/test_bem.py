"""BEM hydro database of the baseline on the coarse mesh (a few frequencies, 72 headings).

Checks against independent references: mirror symmetry of the layout about the x axis (flaps 2
and 3 at heading 0), reciprocity (A and B symmetric), energy (B positive), the Haskind / energy-
flux relation between damping and excitation, the impulse response of an analytic B(omega), and
the cache (a hit returns the same database without solving).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from hydro_fmu.bem import postpro
from hydro_fmu.bem import solve as bem
from hydro_fmu.bem.wave_theory import wavenumber
from hydro_fmu.timedomain.radiation import irf_from_damping

OMEGAS = (0.4, 1.2, 3)  # omega_min, omega_max, n: 0.4, 0.8, 1.2 rad/s (the coarse mesh is
# accurate there: 4 m panels against wavelengths of 43..385 m)
SETTINGS = bem.BemSettings(omega_min=OMEGAS[0], omega_max=OMEGAS[1], n_omega=OMEGAS[2])


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("hexsim_cache")
    old = os.environ.get("HEXSIM_CACHE_DIR")
    os.environ["HEXSIM_CACHE_DIR"] = str(d)
    yield d
    if old is None:
        os.environ.pop("HEXSIM_CACHE_DIR", None)
    else:
        os.environ["HEXSIM_CACHE_DIR"] = old


@pytest.fixture(scope="module")
def db(cache_dir):
    return bem.build_hydro_database(resolution="coarse", settings=SETTINGS)


def _hinge(db, flap):
    return postpro.hinge_dof_vector(flap, db.hinge_axes)


def test_database_shapes_and_contents(db):
    db.validate()
    assert db.n_dof == 24
    assert len(db.headings) == 72
    np.testing.assert_allclose(db.omega, [0.4, 0.8, 1.2])
    assert db.water_depth == 200.0
    # flap hinge axes e_i = n_i x z (kinematics convention)
    np.testing.assert_allclose(db.hinge_axes[0], [0.0, 1.0, 0.0], atol=1e-12)
    # mass of the whole system = displaced mass minus the mooring pull at rest / g (part A)
    m_total = db.mass_matrices[:, 0, 0].sum()
    assert 7.5e6 < m_total < 8.5e6
    # excitation = Froude-Krylov + diffraction, and both are non-trivial
    assert np.abs(db.excitation - db.froude_krylov).max() > 0.01 * np.abs(db.excitation).max()


def test_flaps_2_and_3_mirror_at_heading_0(db):
    """Flap 2 (300 deg) and flap 3 (60 deg) are mirror images about the x axis; at heading 0 their
    hinge-rotation coefficients are equal (the hinge DOFs map onto each other with the same sign:
    rotation is a pseudo-vector, -M e2 = e3)."""
    v2, v3 = _hinge(db, 2), _hinge(db, 3)
    a2, a3 = postpro.project(db.added_mass, v2), postpro.project(db.added_mass, v3)
    b2, b3 = postpro.project(db.radiation_damping, v2), postpro.project(db.radiation_damping, v3)
    x2, x3 = db.excitation[:, 0] @ v2, db.excitation[:, 0] @ v3
    np.testing.assert_allclose(a2, a3, rtol=0.01)
    np.testing.assert_allclose(b2, b3, rtol=0.01)
    np.testing.assert_allclose(x2, x3, rtol=0.01)
    # heave of flaps 2 and 3 likewise; sway of the two is mirrored (opposite sign)
    np.testing.assert_allclose(db.excitation[:, 0, 14], db.excitation[:, 0, 20], rtol=0.01)
    np.testing.assert_allclose(db.excitation[:, 0, 13], -db.excitation[:, 0, 19], rtol=0.01)


def test_added_mass_and_damping_symmetric(db):
    for name, m in (("A", db.added_mass), ("B", db.radiation_damping)):
        scale = np.abs(m).max()
        asym = np.abs(m - m.transpose(0, 2, 1)).max() / scale
        assert asym < 0.02, f"{name} asymmetry {asym:.3%} of its largest entry"
    a_inf = db.added_mass_inf
    assert np.abs(a_inf - a_inf.T).max() / np.abs(a_inf).max() < 0.02


def test_damping_diagonal_non_negative(db):
    diag = np.diagonal(db.radiation_damping, axis1=1, axis2=2)
    assert diag.min() >= -1e-3 * np.abs(db.radiation_damping).max()
    # energy: the radiated power of any motion is >= 0 (symmetric part positive semi-definite)
    for b in db.radiation_damping:
        ev = np.linalg.eigvalsh(0.5 * (b + b.T))
        assert ev.min() >= -0.03 * ev.max()


def test_haskind_relation_flap1(db):
    """B_vv = k / (8 pi rho g c_g) int |X_v(beta)|^2 d beta for flap 1's hinge rotation."""
    v = _hinge(db, 1)
    b = postpro.project(db.radiation_damping, v)
    b_haskind = postpro.haskind_damping(db, v)
    np.testing.assert_allclose(b_haskind, b, rtol=0.05)


@pytest.mark.independent
def test_added_mass_inf_positive(db):
    """A_inf is the fluid's kinetic energy of the bodies' motions (velocity potential with
    phi = 0 on the free surface): symmetric and positive definite over all 24 DOFs, so every
    diagonal entry is positive."""
    a = db.added_mass_inf
    assert np.all(np.isfinite(a))
    assert np.abs(a - a.T).max() < 0.02 * np.abs(a).max()
    assert np.linalg.eigvalsh(0.5 * (a + a.T)).min() > 0
    d = np.diagonal(a)
    assert np.all(d[[2, 8, 14, 20]] > 0) and np.all(d[[4, 10, 16, 22]] > 0)


def test_irf_of_an_analytic_damping():
    """B(w) = w^2 exp(-w^2): K(t) = (2/pi) int_0^inf B cos(wt) dw, known in closed form."""
    w = np.linspace(0.01, 8.0, 800)
    b = (w**2 * np.exp(-(w**2)))[:, None, None]
    t = np.linspace(0.0, 6.0, 61)
    k = irf_from_damping(w, b, t)[:, 0, 0]
    # int_0^inf w^2 e^{-w^2} cos(wt) dw = sqrt(pi)/8 (2 - t^2) e^{-t^2/4}
    exact = (2.0 / np.pi) * np.sqrt(np.pi) / 8.0 * (2.0 - t**2) * np.exp(-(t**2) / 4.0)
    np.testing.assert_allclose(k, exact, atol=2e-4 * np.abs(exact).max())


def test_cache_hit_returns_same_database_without_solving(db, monkeypatch):
    def no_solve(*args, **kwargs):
        raise AssertionError("the cache should have answered")

    monkeypatch.setattr(bem, "solve_bem", no_solve)
    again = bem.build_hydro_database(resolution="coarse", settings=SETTINGS)
    # the file stores BEMIO-normalised values: equal to rounding
    np.testing.assert_allclose(again.added_mass, db.added_mass, rtol=1e-12)
    np.testing.assert_allclose(again.excitation, db.excitation, rtol=1e-12)
    np.testing.assert_allclose(again.irf, db.irf, rtol=1e-12)
    assert again.attrs["cache_key"] == db.attrs["cache_key"]
    # a different solver setting is a different key
    other = bem.BemSettings(omega_min=0.4, omega_max=1.2, n_omega=4)
    with pytest.raises(AssertionError):
        bem.build_hydro_database(resolution="coarse", settings=other)


def test_a_design_sharing_the_hull_reuses_the_solve(db, monkeypatch):
    """A tower change leaves the wetted panels as they are: its database comes from the hull's
    solve (the baseline's, no new solve) with its own mass and stiffness; a hull change is a new
    hull key. (Two solves of one hull are not bit-identical: capytaine's first frequency of a
    solve differs by up to ~1e-3 from run to run in one process, hence the comparison with the
    baseline's own solve.)"""
    from hydro_fmu.bem import cache as hydro_cache
    from hydro_fmu.bem.bodies import make_multibody
    from hydro_fmu.design import mass, meshes
    from hydro_fmu.design.platform import baseline, design_from_dict

    base = baseline()
    tower = design_from_dict({"tower": {"l_t": 0.9 * base.l_t}})

    def no_solve(*args, **kwargs):
        raise AssertionError("the hull cache should have answered")

    monkeypatch.setattr(bem, "solve_bem", no_solve)
    shared = bem.build_hydro_database(tower, "coarse", SETTINGS)
    assert shared.attrs["cache_key"] != db.attrs["cache_key"]
    for name in ("added_mass", "radiation_damping", "excitation", "added_mass_inf", "irf"):
        np.testing.assert_array_equal(getattr(shared, name), getattr(db, name), err_msg=name)
    np.testing.assert_array_equal(shared.mass_matrices, mass.allocate(tower).mass_matrices())
    assert not np.array_equal(shared.mass_matrices, db.mass_matrices)

    def key(design):
        refs = meshes.reference_points(design)
        mb = make_multibody(meshes.submerged_meshes(design, resolution="coarse"), refs)
        return hydro_cache.hull_key(mb, refs, SETTINGS.as_dict())

    assert key(tower) == key(base)
    assert key(design_from_dict({"platform": {"l_s": 0.9 * base.l_s}})) != key(tower)


def test_bad_inputs_are_refused():
    with pytest.raises(HexsimInputError, match="resolution"):
        bem.build_hydro_database(resolution="medium")
    with pytest.raises(HexsimInputError, match="omega"):
        bem.BemSettings(omega_min=2.0, omega_max=1.0).validate()
    with pytest.raises(HexsimInputError, match="water_depth"):
        bem.BemSettings(water_depth=-5.0).validate()


def test_hydro_db_command_writes_files_the_readers_read(db, tmp_path, capsys):
    """``hexsim hydro-db`` (same request as the fixture: answered by the cache) -> BEMIO HDF5,
    capytaine netCDF and the pitch figure; our readers read them back."""
    from hydro_fmu.io import bemio
    from orchestrator.cli import main

    out, nc, png = tmp_path / "db.h5", tmp_path / "db.nc", tmp_path / "pitch.png"
    argv = ["hydro-db", "--resolution", "coarse", "--n-omega", "3", "--omega-min", "0.4"]
    argv += ["--omega-max", "1.2", "--out", str(out), "--nc", str(nc), "--plot", str(png)]
    assert main(argv) == 0
    assert db.attrs["cache_key"] in capsys.readouterr().out
    data = bemio.read_bemio_h5(out)
    np.testing.assert_allclose(data.added_mass, db.added_mass, rtol=1e-12)
    np.testing.assert_allclose(data.excitation, db.excitation, rtol=1e-12)
    assert data.body_names == ["platform", "flap1", "flap2", "flap3"]
    ds = bemio.read_capytaine_netcdf(nc)
    a = ds["added_mass"].sel(omega=0.8, influenced_dof="flap1__Pitch", radiating_dof="flap1__Pitch")
    np.testing.assert_allclose(float(a), db.added_mass[1, 10, 10], rtol=1e-10)
    assert png.stat().st_size > 10_000


def _footprint_integral(polygon: np.ndarray, kx: float, ky: float) -> complex:
    """int exp(i (kx x + ky y)) dA over a convex polygon: fan triangles, 10 x 10 Gauss points."""
    x, w = np.polynomial.legendre.leggauss(10)
    u, v = np.meshgrid((x + 1) / 2, (x + 1) / 2, indexing="ij")
    weight = np.outer(w, w) / 4 * (1 - u)  # Duffy map of the unit square onto the triangle
    total = 0j
    for i in range(1, len(polygon) - 1):
        p0, e1, e2 = polygon[0], polygon[i] - polygon[0], polygon[i + 1] - polygon[0]
        pts = p0 + np.multiply.outer(u, e1) + np.multiply.outer(v * (1 - u), e2)
        area2 = abs(e1[0] * e2[1] - e1[1] * e2[0])
        total += area2 * np.sum(weight * np.exp(1j * (kx * pts[..., 0] + ky * pts[..., 1])))
    return total


@pytest.mark.independent
def test_froude_krylov_heave_of_the_prisms_in_closed_form(db):
    """Heave Froude-Krylov force of each body written apart from capytaine: the incident wave's
    pressure rho g cosh k(z+h)/cosh kh exp(i k (x cos b + y sin b)) (capytaine's convention; deep
    water where the solver takes it) on the horizontal faces of the vertical prisms: up on each
    bottom, down on each submerged top (the pontoon layer's), nothing on the vertical walls.
    The phases between the bodies pin the heading convention."""
    from hydro_fmu.design.geometry import build_geometry
    from hydro_fmu.design.platform import baseline

    geo = build_geometry(baseline())
    rho_g = db.rho * db.g
    for iw, w in enumerate(db.omega):
        h = bem.effective_depth(w, SETTINGS)
        k = wavenumber(w, h, db.g)[0]

        def depth_factor(z, k=k, h=h):
            return np.exp(k * z) if np.isinf(h) else np.cosh(k * (z + h)) / np.cosh(k * h)

        for ih in (0, 12, 30):  # headings 0, 60, 150 deg
            beta = db.headings[ih]
            kx, ky = k * np.cos(beta), k * np.sin(beta)
            ours = np.zeros(4, complex)
            for b, prisms in enumerate(geo.bodies):
                for p in prisms:
                    if p.z0 >= 0.0:
                        continue
                    f = _footprint_integral(p.polygon, kx, ky)
                    if p.bottom_exterior:
                        ours[b] += rho_g * depth_factor(p.z0) * f
                    if p.top_exterior and p.z1 < 0.0:
                        ours[b] -= rho_g * depth_factor(p.z1) * f
            ref = db.froude_krylov[iw, ih, [2, 8, 14, 20]]
            # coarse mesh (4 m panels): within 1 % of the largest body's force, phases included
            assert np.abs(ours - ref).max() <= 0.01 * np.abs(ref).max(), (w, ih, ours, ref)
        # heading 0: flap 1 (x = -24.88 m) meets the crest k (24.88 + 12.44) m after flap 3 (x =
        # +12.44 m): exp(-i k dx) with F ~ exp(+i k x)
        f1, f3 = db.froude_krylov[iw, 0, 8], db.froude_krylov[iw, 0, 20]
        dx = geo.hinge_points[0][0] - geo.hinge_points[2][0]
        assert np.angle(f1 / f3) == pytest.approx(np.angle(np.exp(1j * k * dx)), abs=0.02)
