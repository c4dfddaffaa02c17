"""Sensitivity study: the paper's 108 one-at-a-time designs; invalid ones recorded, not raised."""

from __future__ import annotations

import pytest

from orchestrator.studies.sensitivity import LEVELS, VARIABLES, design_cases, statics_case


def test_108_designs_at_nine_levels():
    cases = design_cases()
    assert len(cases) == 108 == len({c.key for c in cases})
    assert LEVELS[0] == -0.2 and LEVELS[4] == 0.0 and LEVELS[-1] == 0.2
    first = cases[0].inputs
    # the paper's example: the first column's -20 % cell is a draft z_dr = -16.0 m
    assert first["variable"] == "z_dr" and first["design"] == {"platform": {"z_dr": -16.0}}
    labels = [c.inputs["variable"] for c in cases[::9]]
    assert labels == [v[3] for v in VARIABLES]


def test_statics_of_a_design_and_of_an_invalid_one():
    cases = {c.label: c for c in design_cases()}
    bad_inputs = {**cases["l_f +20%"].inputs, "design": {"flap": {"l_f": -1.0}}}
    bad = statics_case(bad_inputs)
    assert bad["valid"] is False and "l_f" in bad["reason"]
    ok = statics_case({**cases["w_z +0%"].inputs, "n_orientations": 50})
    assert ok["valid"] and ok["stable"] and ok["min_gm_m"] > 0
    # mass allocation: total = (buoyancy - mooring pull) / g  (paper's flowchart, 8.07e6 kg)
    assert ok["total_mass_kg"] == pytest.approx(8.07e6, rel=0.02)
    assert sum(ok["body_mass_kg"]) == pytest.approx(ok["total_mass_kg"], rel=1e-9)
