"""The stability study's wall-thickness part in the report: the table saying how the default
shell wall was chosen (the CG above the CB, as the paper states) with the sweep's figures."""

from __future__ import annotations

import json

import pytest

from orchestrator.studies import stability as study
from orchestrator.studies.report import build_report


@pytest.mark.regression
def test_walls_part_reaches_the_report(tmp_path):
    out = tmp_path / "results" / "stability"
    files = out / "files"
    files.mkdir(parents=True)
    flat = study.stability_case(
        {"part": "walls", "design": None, "thicknesses_m": [0.02, 0.06]}, files=str(files)
    )
    assert flat["cg_above_cb_at_design_m"] == pytest.approx(0.119, abs=0.005)  # 3 cm default
    derived = study.post(None, out)
    assert derived["cg_above_cb_m"] == pytest.approx(0.119, abs=0.005)
    assert derived["cg_equals_cb_wall_m"] == pytest.approx(0.0277, abs=1e-4)
    assert "files/study_walls.png" in derived["figures"]
    (table,) = derived["inline_tables"]
    assert "3 cm puts the system CG +0.12 m above the CB" in table["title"]
    assert "2.77 cm" in table["title"] and "is the default by that statement" in table["title"]
    assert table["rows"] == [["2", "-0.40", "17.83", "47.5", "2.61"],
                             ["6", "+1.71", "15.73", "40", "1.00"]]  # fmt: skip
    rec = {"study": "stability", "settings": {}, "n_cases": 1, "n_ok": 1, **derived}
    (out / "study.json").write_text(json.dumps(rec))
    _, md = build_report(tmp_path / "results", tmp_path / "report")
    text = md.read_text()
    assert "Shell wall thickness (the paper gives none)" in text
    assert "| 6 | +1.71 | 15.73 | 40 | 1.00 |" in text
