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


def _ssp(path, guids):
    import io
    import zipfile

    with zipfile.ZipFile(path, "w") as z:
        for comp, guid in guids.items():
            buf = io.BytesIO()
            with zipfile.ZipFile(buf, "w") as fmu:
                fmu.writestr("modelDescription.xml", f'<fmiModelDescription fmiVersion="2.0" '
                             f'guid="{guid}" generationTool="PythonFMU 0.7.0" '
                             f'generationDateAndTime="2026-01-02T03:04:05Z"/>')  # fmt: skip
            z.writestr(f"resources/{comp}.fmu", buf.getvalue())
    return path


def test_version_names_the_build_of_each_fmu(tmp_path, capsys):
    guids = {"hydro": "{1111-aaaa}", "turbine": "{2222-bbbb}"}
    ssp = _ssp(tmp_path / "hexplatform.ssp", {"hydro": "{1111-aaaa}", "turbine": "{9999-new}"})
    meta = {"fmu_guids": guids, "system_file": str(ssp)}
    w = ResultWriter(tmp_path / "r.h5", ["x"], {"x": "m"}, {}, meta)
    w.append([0.0, 1.0])
    w.close(True)
    assert main(["--version", str(tmp_path / "r.h5")]) == 0
    out = capsys.readouterr().out
    assert (
        f"hydro    guid {{1111-aaaa}} in {ssp} (PythonFMU 0.7.0, built 2026-01-02T03:04:05Z)" in out
    )
    assert f"turbine  guid {{2222-bbbb}} (rebuilt since: {ssp} now holds {{9999-new}})" in out
