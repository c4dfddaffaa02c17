"""``hexsim --version [RESULT]``: the package's version, and the software and FMUs of a result."""

from __future__ import annotations

from importlib.metadata import version

from orchestrator.cli import main
from orchestrator.results import ResultWriter


def test_version_alone(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"hexsim {version('hexsim')}"


def test_version_of_a_result(tmp_path, capsys):
    guids = {"hydro": "{1111-aaaa}", "turbine": "{2222-bbbb}", "mooring": "{3333-cccc}"}
    w = ResultWriter(tmp_path / "r.h5", ["x"], {"x": "m"}, {}, {"fmu_guids": guids})
    w.append([0.0, 1.0])
    w.close(True)
    assert main(["--version", str(tmp_path / "r.h5")]) == 0
    out = capsys.readouterr().out
    for comp, guid in guids.items():
        assert f"FMU {comp:8s} guid {guid}" in out
    assert f"fmpy         {version('fmpy')}" in out  # the software the result recorded
    assert main(["--version", str(tmp_path / "none.h5")]) == 2
    assert "none.h5: no such result file" in capsys.readouterr().err
