"""Stability studies against the paper's published figures ([paper.stability]), gate, CLI."""

import json

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from hydro_fmu.design import stability as st
from hydro_fmu.design.hydrostatics import HydrostaticModel
from hydro_fmu.design.mass import allocate
from hydro_fmu.design.platform import baseline

# shared/reference/published-figures.toml [paper.stability]
PAPER_PITCH_BELOW, PAPER_PITCH_ABOVE = -55.0, 40.0
PAPER_PARAMETRIC = 37.0


def test_study_b_pitch_limits_within_5_deg_of_the_paper(tmp_path):
    s = st.study_b(baseline(), tmp_path)
    # baseline.md's GM ~ 18 m is for 2 cm walls; a wall moves GM by exactly -delta z_G
    rise = allocate(baseline()).cg_above_cb - allocate(baseline().with_walls(0.02)).cg_above_cb
    assert s["gm_upright_m"] == pytest.approx(17.9 - rise, abs=0.5)
    assert abs(s["unstable_below_deg"] - PAPER_PITCH_BELOW) <= 5.0
    assert abs(s["unstable_above_deg"] - PAPER_PITCH_ABOVE) <= 5.0
    assert (tmp_path / "study_b.csv").stat().st_size > 0
    assert (tmp_path / "study_b.png").stat().st_size > 0
    data = np.genfromtxt(tmp_path / "study_b.csv", delimiter=",", names=True)
    # the waterplane area drops once flap 1 leaves the water (pitch > ~35 deg) ...
    assert data["waterplane_area_m2"][data["pitch_deg"] == 50.0][0] < 0.5 * 436
    # ... and GM follows it (the paper's observation)
    assert data["gm_long"][data["pitch_deg"] == 50.0][0] < 0


@pytest.mark.xfail(
    strict=True,
    reason="where GM_L turns negative at large pitch is set by the waterplane left (bow up, flap "
    "1 leaves it: 436 -> 143 m2 at +36 deg; bow down it shrinks steadily, 293 m2 at -50 deg) "
    "against the system's CoG: our flaps are 5.5 m thick and our masses from "
    "hydro_fmu.design.platform, "
    "neither given by the paper; ours -50 / +36 deg (1 deg grid), the paper's -55 / +40 deg",
)
def test_study_b_pitch_limits_of_the_paper():
    s = st.study_b(baseline(), None)
    assert s["unstable_below_deg"] == pytest.approx(PAPER_PITCH_BELOW, abs=1.0)  # one grid step
    assert s["unstable_above_deg"] == pytest.approx(PAPER_PITCH_ABOVE, abs=1.0)


@pytest.fixture(scope="module")
def study_a(tmp_path_factory):
    out = tmp_path_factory.mktemp("study_a")
    s = st.study_a(baseline(), out, step_deg=5.0)
    maps = {}
    for kind in ("slurry", "water"):
        d = np.genfromtxt(out / f"study_a_{kind}.csv", delimiter=",", names=True)
        n = int(round(np.sqrt(d.size)))
        maps[kind] = {k: d[k].reshape(n, n) for k in ("flap2_deg", "flap3_deg", "gm_min")}
    return s, maps, out


@pytest.mark.independent
def test_study_a_slurry_more_stable_than_water(study_a):
    s, maps, out = study_a
    slurry, water = s["cases"]["slurry"], s["cases"]["water"]
    assert "platform keeps slurry" in water["ballast"]
    gs, gw = maps["slurry"]["gm_min"], maps["water"]["gm_min"]
    # the same mass of water fills the flaps higher than slurry: same hull, higher CoG, so a
    # smaller GM at every flap configuration, hence a narrower stable range
    assert np.all(gw < gs)
    assert water["stable_flap_range_deg"] < slurry["stable_flap_range_deg"]
    # flaps 2 (300 deg) and 3 (60 deg) are mirror images about the x axis, as is flap 1 (180 deg):
    # swapping their angles mirrors the system, which leaves GM about the weakest axis unchanged
    np.testing.assert_allclose(gs, gs.T, rtol=1e-6, atol=1e-9)
    assert np.all(maps["slurry"]["flap2_deg"] == maps["slurry"]["flap3_deg"].T)
    # beyond 48.6 deg a flap is wholly submerged (its top corner: 22 cos a + 2.75 sin a < 16.62 m),
    # so with flap 1 at 60 deg and flaps 2, 3 beyond it only the column pierces the water and
    # GM = z_B - z_G + 0.004 m: the stable range cannot reach further than GM allows there
    assert slurry["gm_min_m"] < 0  # some extreme flap pairs are unstable
    for f in ("study_a_slurry.csv", "study_a_water.csv", "study_a.png", "study_a_summary.json"):
        assert (out / f).exists()


@pytest.mark.independent
def test_flaps_past_their_top_corner_leave_only_the_column_in_the_waterplane():
    """Flap 1 at 60 deg, flaps 2 and 3 at +-50 deg (> 48.6 deg): the waterplane is the 5.5 m
    column's alone: pi d^2 / 4 = 23.76 m2, I = pi d^4 / 64 = 44.9 m4 about both axes, centred."""
    q = np.zeros(9)
    q[6:] = np.radians([60.0, 50.0, -50.0])
    s = HydrostaticModel(baseline()).state(q)
    assert s["area"] == pytest.approx(np.pi / 4 * 5.5**2, rel=1e-3)
    assert s["I_xx"] == pytest.approx(np.pi / 64 * 5.5**4, rel=5e-3)
    assert s["I_yy"] == pytest.approx(np.pi / 64 * 5.5**4, rel=5e-3)
    assert np.abs(s["wp_centre"]).max() < 1e-6
    # at 48 deg flap 2's top corner (22 cos 48 + 2.75 sin 48 = 16.76 m above the hinge) is still
    # out of the water, 16.62 m above it
    q[6:] = np.radians([60.0, 48.0, -48.0])
    assert HydrostaticModel(baseline()).state(q)["area"] > 1.2 * np.pi / 4 * 5.5**2


@pytest.mark.xfail(
    strict=True,
    reason="the paper's slurry +-40 deg is where a thin 22 m flap would be wholly submerged "
    "(acos(16.62 / 22) = 40.9 deg); our 5.5 m thick flaps keep a waterplane to 48.6 deg, and "
    "past it GM = z_B - z_G is a fraction of a metre set by masses the paper does not give: "
    "ours is +-45 (slurry) and +-40 (water) on this 5 deg grid",
)
def test_study_a_ranges_of_the_paper(study_a):
    s = study_a[0]
    # the paper: slurry +-40 deg, water +-30 deg (within half a grid step)
    assert s["cases"]["slurry"]["stable_flap_range_deg"] == pytest.approx(40.0, abs=2.5)
    assert s["cases"]["water"]["stable_flap_range_deg"] == pytest.approx(30.0, abs=2.5)


def test_study_c_reduced_grid(tmp_path):
    s = st.study_c(baseline(), tmp_path, pitch_step_deg=4.0, flap_levels_deg=(-40.0, 0.0, 40.0))
    lo, hi = s["stable_pitch_mean_gm_deg"]
    assert abs(hi - PAPER_PARAMETRIC) <= 5.0
    assert lo <= -PAPER_PARAMETRIC  # the bow-down side is more stable (flap 1 submerges)
    assert (tmp_path / "study_c.png").exists()


@pytest.mark.slow
def test_study_c_full(tmp_path):
    s = st.study_c(baseline(), tmp_path)
    assert s["configurations"] == 61 * 125
    assert abs(s["stable_pitch_mean_gm_deg"][1] - PAPER_PARAMETRIC) <= 5.0


def test_study_d_and_the_gate(tmp_path):
    s = st.study_d(baseline(), tmp_path, n=200, seed=1)
    assert s["stable"] and s["min_gm_m"] > 0
    again = st.study_d(baseline(), None, n=200, seed=1)
    assert again["min_gm_m"] == s["min_gm_m"]  # seeded
    thin = baseline().replace(w_f=3.0)  # thin flaps: too little waterplane inertia
    v = st.check_stable(thin, n=200)
    assert not v.stable and v.min_gm_m < 0
    with pytest.raises(HexsimInputError) as e:
        st.require_stable(thin, n=200)
    assert e.value.field == "design"


def test_cli_design_json(capsys):
    from orchestrator.cli import main

    assert main(["design", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    for k in (
        "footprint_m2",
        "displaced_volume_m3",
        "buoyancy_N",
        "mooring_target_N",
        "total_mass_kg",
        "waterplane_area_m2",
        "gm_longitudinal_m",
        "gm_transverse_m",
    ):
        assert np.isfinite(r[k])
    assert r["footprint_m2"] == pytest.approx(2145, rel=0.005)
    assert r["buoyancy_N"] == pytest.approx(8.0e7, rel=0.03)
    assert r["mooring_target_N"] == pytest.approx(1.05e6, rel=0.03)
    assert r["gm_longitudinal_m"] > 0
    for b in ("platform", "flap1", "flap2", "flap3"):
        assert r["bodies"][b]["mass_kg"] > 0 and len(r["bodies"][b]["cog_m"]) == 3


def test_cli_stability_and_bad_design(tmp_path, capsys):
    from orchestrator.cli import main

    assert main(["stability", "d", "--n", "50", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "study_d.csv").exists()
    bad = tmp_path / "bad.toml"
    bad.write_text("[flap]\nl_f = 100.0\n")
    assert main(["design", str(bad)]) == 2
    assert "flap.l_f" in capsys.readouterr().err
