"""Mass allocation: the paper's flowchart figures, conservation, flap cog, analytic inertia."""

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from hydro_fmu.design.mass import allocate
from hydro_fmu.design.platform import Design, baseline


@pytest.fixture(scope="module")
def mp():
    return allocate(baseline())


def test_flowchart_figures(mp):
    d = baseline()
    assert mp.buoyancy == pytest.approx(8.0e7, rel=0.03)  # paper: about 0.8e8 N
    assert mp.mooring_target == pytest.approx(1.05e6, rel=0.03)  # paper eq. f_bouy
    assert mp.displaced_volume / 13917 == pytest.approx(0.57, abs=0.01)  # paper: 57 % of OC4
    # total mass balances buoyancy minus the mooring pull
    assert mp.total_mass * d.g == pytest.approx(mp.buoyancy - mp.mooring_target, rel=1e-12)
    rest = mp.total_mass - mp.tower_mass - mp.rna_mass
    plat = mp.mass[0] - mp.tower_mass - mp.rna_mass
    assert plat == pytest.approx(0.4 * rest, rel=1e-12)
    assert mp.mass[1:] == pytest.approx([0.2 * rest] * 3, rel=1e-12)
    # by hand (baseline.md step 5): V = 7970.7 m3 of vertical prisms (tests/hydro/
    # test_hydrostatics.py), M = rho V (1 - 1.839e6 / 1.3994e8) = 8.062e6 kg; less the tower
    # (as allocated) and the 350 t RNA, a fifth each: 0.2 (8.062e6 - 0.237e6 - 0.35e6) = 1.495e6 kg
    v_prisms = 7970.68
    m_total = d.rho_water * v_prisms * (1 - d.mooring_reference_pull / d.mooring_reference_buoyancy)
    assert mp.displaced_volume == pytest.approx(v_prisms, rel=1e-5)
    assert mp.total_mass == pytest.approx(m_total, rel=1e-5)
    assert mp.mass[1] == pytest.approx(0.2 * (m_total - mp.tower_mass - 350e3), rel=1e-5)
    assert mp.mass[1] == pytest.approx(1.49e6, rel=0.01)
    # shell + ballast = allotted mass, ballast fits and fills from the bottom
    assert np.all(mp.ballast_volume < mp.inside_volume)
    assert mp.fill_level[0] < d.z_dr + d.w_z  # slurry stays in the pontoon layer
    # orders of magnitude of baseline.md (its hand estimate is for 2 cm walls): system cog
    # about -9.7 m, flaps about -14 m
    mp2 = allocate(d.with_walls(0.02))
    assert mp2.system_cog[2] == pytest.approx(-9.7, abs=0.3)
    assert mp2.cog[1, 2] == pytest.approx(-14.0, abs=0.3)


def test_tower_from_geometry_vs_paper():
    """The baseline tower is the OC4 floating tower (6.5 m at the base): the paper's 249 t with
    its cog 43.34 m above SWL. Closed form of a tube with diameter D and wall t linear in height:
    m = rho pi L [mean(t D) - mean(t^2)], mean(f g) = (f0 g0 + f1 g1)/3 + (f0 g1 + f1 g0)/6."""
    d = baseline()
    mp = allocate(d)

    def mean(f0, f1, g0, g1):
        return (f0 * g0 + f1 * g1) / 3 + (f0 * g1 + f1 * g0) / 6

    m = d.rho_tower * np.pi * d.l_t * (
        mean(d.b_b, d.b_t, d.d_b, d.d_t) - mean(d.b_b, d.b_t, d.b_b, d.b_t)
    )
    assert (d.d_b, d.d_t, d.b_b, d.b_t, d.l_t) == (6.5, 3.87, 0.027, 0.019, 77.6)
    assert mp.tower_mass == pytest.approx(m, rel=1e-9)  # 249.65 t
    assert mp.tower_mass == pytest.approx(249.0e3, rel=0.005)
    assert mp.tower_cog_z == pytest.approx(43.34, abs=0.05)
    # the land-based tower's 6.0 m base would give 237 t (the model before issue 13)
    assert allocate(Design(d_b=6.0)).tower_mass == pytest.approx(237.0e3, rel=0.005)


def test_turbine_fmu_carries_the_same_tower():
    from turbine_fmu.spec import TurbineSpec

    mp, s = allocate(baseline()), TurbineSpec()
    assert s.tower_mass == pytest.approx(mp.tower_mass, rel=1e-12)
    assert s.tower_cog == pytest.approx(mp.tower_cog_z, rel=1e-12)
    d = baseline()
    assert (s.tower_base_diameter, s.tower_top_diameter) == (d.d_b, d.d_t)
    assert (s.tower_base_thickness, s.tower_top_thickness) == (d.b_b, d.b_t)
    assert (s.tower_base, s.tower_top) == (d.z_fr, d.tower_top_z)


def test_flap_cog_on_the_hinge_vertical(mp):
    for i in range(3):
        dxy = mp.cog[1 + i, :2] - mp.hinge_points[i, :2]
        assert np.linalg.norm(dxy) < 1e-9


def test_flap_inertia_about_hinge_analytic(mp):
    """Shell = outer box - inner box, ballast = box at the bottom of the inside, about the hinge."""
    d = baseline()
    t = d.wall_flap
    rho_s = d.rho_steel

    def box_about_hinge(rho, w, h, z0):  # solid w (radial) x h box, bottom z0 above the hinge
        m = rho * d.l_f * w * h if w == d.w_f else rho * (d.l_f - 2 * t) * w * h
        zc = z0 + h / 2
        return m, m * ((w**2 + h**2) / 12 + zc**2)

    _, I_out = box_about_hinge(rho_s, d.w_f, d.h_f, 0.0)
    _, I_in = box_about_hinge(rho_s, d.w_f - 2 * t, d.h_f - 2 * t, t)
    hb = mp.fill_level[1] - (d.z_hinge + t)
    _, I_b = box_about_hinge(mp.ballast_density[1], d.w_f - 2 * t, hb, t)
    assert mp.flap_inertia_about_hinge(1) == pytest.approx(I_out - I_in + I_b, rel=1e-9)
    # baseline.md's hand estimate, for 2 cm walls (3 cm: 7.2e7)
    mp2 = allocate(d.with_walls(0.02))
    assert mp2.flap_inertia_about_hinge(1) == pytest.approx(5.0e7, rel=0.1)


@pytest.mark.independent
def test_mass_matrix_symmetric_positive(mp):
    for M in mp.mass_matrices():
        assert np.allclose(M, M.T)
        assert np.all(np.linalg.eigvalsh(M) > 0)
    # flap 1 (normal -x, side along y) by hand about its hinge: steel outer box - inner box,
    # ballast a box filling the inside from the bottom; each box (a, b, c) along (x, y, z),
    # centred on the hinge vertical with its centre zc above the hinge
    d = baseline()
    t, lf, wf, hf = d.wall_flap, d.l_f, d.w_f, d.h_f
    hb = mp.fill_level[1] - (d.z_hinge + t)
    boxes = [  # (density, a, b, c, z0)
        (d.rho_steel, wf, lf, hf, 0.0),
        (-d.rho_steel, wf - 2 * t, lf - 2 * t, hf - 2 * t, t),
        (mp.ballast_density[1], wf - 2 * t, lf - 2 * t, hb, t),
    ]
    m = mz = 0.0
    inertia = np.zeros(3)
    for rho, a, b, c, z0 in boxes:
        mb, zc = rho * a * b * c, z0 + c / 2
        m, mz = m + mb, mz + mb * zc
        inertia += mb * np.array([(b**2 + c**2) / 12 + zc**2, (a**2 + c**2) / 12 + zc**2,
                                  (a**2 + b**2) / 12])  # fmt: skip
    M = mp.mass_matrix(1)
    np.testing.assert_allclose(np.diag(M)[:3], m, rtol=1e-9)
    assert M[0, 4] == pytest.approx(mz, rel=1e-9)  # m z_G: the coupling of surge and pitch
    np.testing.assert_allclose(np.diag(M)[3:], inertia, rtol=1e-9)
    off = M[3:, 3:] - np.diag(np.diag(M)[3:])
    assert np.abs(off).max() < 1e-9 * inertia.max()


def test_ballast_that_does_not_fit_names_the_field():
    with pytest.raises(HexsimInputError) as e:
        allocate(baseline().with_ballast("water"))  # 2,545 m3 of water, 1,305 m3 inside
    assert e.value.field == "ballast.platform"
    mp = allocate(baseline().replace(ballast_flaps="water"))
    assert mp.cog[1, 2] > allocate(baseline()).cog[1, 2]  # water ballast sits higher


def test_mix_ballast_between_slurry_and_water():
    base = baseline()
    mix = allocate(base.replace(ballast_flaps="mix", mix_slurry_fraction=0.5))
    assert mix.ballast_density[1] == pytest.approx(0.5 * 5000 + 0.5 * 1025)
    slurry = allocate(base)
    water = allocate(base.replace(ballast_flaps="water"))
    assert slurry.fill_level[1] < mix.fill_level[1] < water.fill_level[1]
    assert slurry.cog[1, 2] < mix.cog[1, 2] < water.cog[1, 2]
    assert mix.mass[1] == pytest.approx(slurry.mass[1], rel=1e-12)  # same allotted mass
