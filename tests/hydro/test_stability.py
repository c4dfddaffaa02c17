"""Stability studies against the paper's published figures ([paper.stability]), gate, CLI."""

import json

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from hydro_fmu import stability as st
from hydro_fmu.design import baseline

# shared/reference/published-figures.toml [paper.stability]
PAPER_PITCH_BELOW, PAPER_PITCH_ABOVE = -55.0, 40.0
PAPER_PARAMETRIC = 37.0


def test_study_b_pitch_limits_within_5_deg_of_the_paper(tmp_path):
    s = st.study_b(baseline(), tmp_path)
    assert s["gm_upright_m"] == pytest.approx(17.9, abs=0.5)
    assert abs(s["unstable_below_deg"] - PAPER_PITCH_BELOW) <= 5.0
    assert abs(s["unstable_above_deg"] - PAPER_PITCH_ABOVE) <= 5.0
    assert (tmp_path / "study_b.csv").stat().st_size > 0
    assert (tmp_path / "study_b.png").stat().st_size > 0
    data = np.genfromtxt(tmp_path / "study_b.csv", delimiter=",", names=True)
    # the waterplane area drops once flap 1 leaves the water (pitch > ~35 deg) ...
    assert data["waterplane_area_m2"][data["pitch_deg"] == 50.0][0] < 0.5 * 436
    # ... and GM follows it (the paper's observation)
    assert data["gm_long"][data["pitch_deg"] == 50.0][0] < 0


def test_study_a_slurry_more_stable_than_water(tmp_path):
    s = st.study_a(baseline(), tmp_path, step_deg=5.0)
    slurry, water = s["cases"]["slurry"], s["cases"]["water"]
    # the paper: slurry +-40 deg, water +-30 deg; ours (see the note): 45-47.5 and 40-42.5
    assert water["stable_flap_range_deg"] < slurry["stable_flap_range_deg"]
    assert 35.0 <= slurry["stable_flap_range_deg"] <= 50.0
    assert 25.0 <= water["stable_flap_range_deg"] <= 45.0
    assert slurry["gm_min_m"] < 0  # some extreme flap pairs are unstable
    assert "platform keeps slurry" in water["ballast"]
    for f in ("study_a_slurry.csv", "study_a_water.csv", "study_a.png", "study_a_summary.json"):
        assert (tmp_path / f).exists()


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
