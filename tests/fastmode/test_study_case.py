"""Fast mode in the studies: one engine case, and the rule choosing the time-domain designs."""

from __future__ import annotations

import pandas as pd
import pytest

from fastmode.study_case import fd_case, select_for_time_domain


@pytest.mark.regression
def test_select_for_time_domain_keeps_the_best_and_the_baselines():
    t = pd.DataFrame({
        "status": ["ok", "ok", "ok", "ok", "error"],
        "in.variable": ["l_f", "l_f", "h_f", "h_f", "h_f"],
        "in.level": [0.0, 0.2, -0.2, 0.1, 0.2],
        "wec_power_W": [5.0e5, 6.0e5, 5.5e5, 4.0e5, 9.9e5],
    })  # fmt: skip
    assert select_for_time_domain(t, within=10.0) == [("h_f", -0.2), ("l_f", 0.0), ("l_f", 0.2)]


@pytest.mark.smoke
def test_fd_case_gives_the_summary_keys():
    from orchestrator.studies.cases import builtin_scenario, with_changes

    scen = with_changes(builtin_scenario("baseline-0deg"), {"duration": 300.0})
    out = fd_case({"kind": "fd", "scenario": scen})
    assert out["duration_s"] == pytest.approx(300.0)
    assert out["wec_power_W"] > 0 and len(out["flap_power_W"]) == 3
    assert 2e6 < out["turbine_power_W"] < 5.1e6
