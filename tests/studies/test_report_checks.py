"""The study report: every figure it names exists (or is flagged), the HTML is well formed
(html5lib, the WHATWG parser, in strict mode), its references resolve, it has a print layout."""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess

import pytest

from orchestrator.studies.report import (
    broken_references,
    build_report,
    missing_figures,
    report_command,
)

html5lib = pytest.importorskip("html5lib")


def _png(path):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    fig.savefig(path)
    plt.close(fig)


@pytest.fixture()
def results(tmp_path):
    pc = tmp_path / "results" / "power-curve"
    pc.mkdir(parents=True)
    _png(pc / "power_curve.png")
    (pc / "power_curve.csv").write_text("wind_ms,power_kW\n12,5000\n")
    rec = {
        "study": "power-curve",
        "settings": {"duration_s": 150},
        "figures": ["power_curve.png"],
        "n_cases": 3,
        "n_ok": 3,
        "command": "hexsim study power-curve",
        "aep_weibull_GWh": 17.0,
        "inline_tables": [{"title": "trends", "head": ["metric", "ours"], "rows": [["a", "<b>"]]}],
    }
    (pc / "study.json").write_text(json.dumps(rec))
    loose = tmp_path / "results" / "extra"
    loose.mkdir()
    _png(loose / "plot.png")
    return tmp_path / "results"


def _strict_parse(text: str) -> None:
    html5lib.HTMLParser(strict=True).parse(text)


def test_report_is_well_formed_and_complete(results, tmp_path):
    html_path, _ = build_report(results, tmp_path / "report")
    text = html_path.read_text()
    _strict_parse(text)  # raises on any WHATWG parse error
    assert missing_figures(results) == []
    assert broken_references(html_path) == []
    assert text.count("<img ") == 2 and "&lt;b&gt;" in text  # table text escaped
    with pytest.raises(html5lib.html5parser.ParseError):  # the check can fail
        _strict_parse(text.replace("</table>", "", 1).replace("</body></html>", ""))


def test_print_layout(results, tmp_path):
    text = build_report(results, tmp_path / "report")[0].read_text()
    style = text[text.index("<style>") : text.index("</style>")]
    media = style[style.index("@media print{") :]
    for rule in ("@page{size:A4", "h2{break-before:page}", "break-inside:avoid"):
        assert rule in media, rule


def test_a_missing_figure_is_flagged(results, tmp_path, capsys):
    manifest = results / "power-curve" / "study.json"
    rec = json.loads(manifest.read_text())
    rec["figures"].append("figures/gone.png")
    manifest.write_text(json.dumps(rec))
    assert missing_figures(results) == ["power-curve: figures/gone.png"]
    args = argparse.Namespace(results=str(results), out=str(tmp_path / "report"))
    assert report_command(args) == 1
    assert "missing figure power-curve: figures/gone.png" in capsys.readouterr().err
    text = (tmp_path / "report" / "report.html").read_text()
    assert "Missing figure: <code>figures/gone.png</code>" in text
    _strict_parse(text)
    (results / "extra" / "plot.png").unlink()  # a figure gone after the report was written
    assert broken_references(tmp_path / "report" / "report.html") == ["../results/extra/plot.png"]


@pytest.mark.slow
def test_report_renders_in_headless_chromium(results, tmp_path):
    """Debian's chromium prints the report to PDF; each study after the first starts a page."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if not exe:
        pytest.skip("chromium not installed (apt-get install chromium)")
    html_path, _ = build_report(results, tmp_path / "report")
    pdf = tmp_path / "report.pdf"
    subprocess.run(
        [exe, "--headless", "--no-sandbox", "--disable-gpu", f"--print-to-pdf={pdf}",
         "--no-pdf-header-footer", html_path.as_uri()],
        check=True, capture_output=True, timeout=120,
    )  # fmt: skip
    data = pdf.read_bytes()
    assert data[:5] == b"%PDF-"
    pages = len(re.findall(rb"/Type\s*/Page(?![a-z])", data))
    assert pages >= 2  # the second study starts a new page (@media print)
