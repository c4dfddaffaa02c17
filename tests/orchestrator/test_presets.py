"""Named presets (issue 14, item 4): ``preset = "paper"`` in a scenario, ``--preset paper`` on the
studies; the scenario's own parameters override the preset. The coupled check (slow): with the
paper preset the flap-pitch runs at theta1 = -/+55 deg are within 1 deg of the paper's
+5.54 / -5.24 deg (shared/reference/published-figures.toml)."""

from __future__ import annotations

import math

import pytest

from hexsim_common.errors import HexsimInputErrors
from orchestrator.presets import PRESETS
from orchestrator.scenarios import builtin_text, parse_scenario
from orchestrator.studies.engine import Case
from orchestrator.studies.options import with_preset

PAPER = {"hydro.hydrostatics": 0, "hydro.viscous_drag": False, "turbine.omega_pc": 0.33}


def test_paper_preset_sets_the_paper_choices_and_parameters_override_it():
    text = builtin_text("baseline-0deg")
    default = parse_scenario(text).start_values()
    paper = parse_scenario('preset = "paper"\n' + text).start_values()
    for full, value in PAPER.items():
        comp, var = full.split(".")
        assert paper[comp][var] == value
        assert var not in default.get(comp, {})  # default: the FMUs' own values
    assert paper["turbine"]["zeta_pc"] == 5.1 and paper["turbine"]["kp_float"] == 0.31
    own = parse_scenario(
        'preset = "paper"\n' + text + '\n[parameters]\n"hydro.hydrostatics" = 1\n'
        '"turbine.zeta_pc" = 1.0\n'
    ).start_values()
    assert own["hydro"]["hydrostatics"] == 1 and own["turbine"]["zeta_pc"] == 1.0
    assert own["hydro"]["viscous_drag"] is False
    assert set(PRESETS) == {"default", "paper"}


def test_unknown_preset_is_named():
    with pytest.raises(HexsimInputErrors, match="preset.*'papr'"):
        parse_scenario('preset = "papr"\nduration = 1.0\nstep = 0.1\n')


def test_study_preset_reaches_each_coupled_case():
    scen = {"duration": 10.0, "step": 0.1}
    cases = [
        Case("s", {"scenario": scen}, "a"),
        Case("s", {"scenario": {**scen, "preset": "default"}}, "b"),  # its own: kept
        Case("s", {"kind": "static"}, "c"),
    ]
    assert with_preset(cases, "default") == cases
    out = with_preset(cases, "paper")
    assert out[0].inputs["scenario"]["preset"] == "paper"
    assert out[1].inputs["scenario"]["preset"] == "default"
    assert out[2].inputs == {"kind": "static"}
    assert "preset" not in scen  # not mutated
    assert out[0].key != cases[0].key  # results of the two presets are not mixed


def test_flap_pitch_paper_cases_take_the_preset_hydrostatics():
    from orchestrator.studies import flap_pitch as fp
    from orchestrator.studies.cases import _toml_text

    (case,) = fp.time_domain_cases([55.0], 600.0, 100.0, preset="paper")
    scen = case.inputs["scenario"]
    assert scen["preset"] == "paper" and fp.NONLINEAR not in scen["parameters"]
    values = parse_scenario(_toml_text(scen)).start_values()
    assert values["hydro"]["hydrostatics"] == 0 and values["hydro"]["pto_mode"] == 1


@pytest.mark.slow
def test_flap_pitch_with_the_paper_preset_matches_the_paper(tmp_path):
    from orchestrator.studies import flap_pitch as fp
    from orchestrator.studies.cases import prepare_system, run_case

    path, _ = prepare_system()
    paper = {-55.0: 5.54, 55.0: -5.24}
    got = {}
    for case in fp.time_domain_cases([-55.0, 55.0], 600.0, 100.0, preset="paper"):
        res = run_case(case.inputs, system=path)
        got[case.inputs["flap1_deg"]] = math.degrees(res[f"mean:{fp.PITCH_VAR}"])
    print("paper preset flap-pitch:", got, "paper:", paper)
    for th, ref in paper.items():
        assert got[th] == pytest.approx(ref, abs=1.0)


def test_flap_pitch_report_shows_both_presets_beside_the_paper(tmp_path):
    import pandas as pd

    from orchestrator.studies import flap_pitch as fp

    rows = []
    for th, default, paper in ((-55.0, 9.9, 6.0), (0.0, 0.1, None), (55.0, 3.9, -5.58)):
        rows.append({"status": "ok", "in.kind": "time-domain", "in.flap1_deg": th,
                     "pitch_mean_deg": default})  # fmt: skip
        if paper is not None:
            rows.append({"status": "ok", "in.kind": "time-domain", "in.flap1_deg": th,
                         "in.preset": "paper", "pitch_mean_deg": paper})  # fmt: skip
    for th in (-55.0, 55.0):
        rows.append({"status": "ok", "in.kind": "static", "in.flap1_deg": th, "pitch_deg": 1.0,
                     "flap1_buoyancy_torque_Nm": 1e6, "flap1_weight_torque_Nm": -1e6})  # fmt: skip
    derived = fp.post(pd.DataFrame(rows), tmp_path)
    assert derived["time_domain_pitch_deg_at_flap1_minus55"] == 9.9
    assert derived["paper_preset_pitch_deg_at_flap1_plus55"] == -5.58
    pitch, choices = derived["inline_tables"]
    assert pitch["rows"][0][:4] == ["-55", "+5.54", "+6.00", "+9.90"]
    assert {r[0] for r in choices["rows"]} == set(PRESETS["paper"])
    # a study run with --preset paper only: its own runs are the main curve, no side table
    paper_only = [r for r in rows if "in.preset" in r or "pitch_deg" in r]
    only = fp.post(pd.DataFrame(paper_only), tmp_path)
    assert only["time_domain_pitch_deg_at_flap1_plus55"] == -5.58 and "inline_tables" not in only
