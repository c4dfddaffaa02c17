"""OpenFAST channel tables: hexsim -> .out/.outb -> reader round trip; pCrunch reads the export.

pCrunch (NREL's post-processor, its own .out/.outb parsers) is the independent reader: its
statistics of an exported channel must equal hexsim's, converted to OpenFAST's unit. The genuine
OpenFAST run that pCrunch ships (AOC_WSt, as .out and .outb) checks hexsim's reader against it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.openfast import CHANNELS, read_openfast, write_openfast
from orchestrator.results import load_results
from tests.orchestrator.regular_wave_runs import write_regular_wave_run

pcrunch = pytest.importorskip("pCrunch")
EPS32 = float(np.finfo(np.float32).eps)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("of") / "regular.h5"
    return write_regular_wave_run(path, 2.0, 8.0, duration=120.0, step=0.05)


def _precision(fmt: str, x: np.ndarray) -> float:
    """What the format keeps of a channel: 7 digits as text, int16 of the range plus float32
    scale and offset as binary."""
    big = float(np.abs(x).max())
    if fmt == ".out":
        return 5e-7 * big + 1e-300
    return 1.01 * float(np.ptp(x)) / 65535 + 4 * EPS32 * big


@pytest.mark.parametrize("fmt", [".out", ".outb"])
def test_round_trip_gives_the_same_names_and_values(run, tmp_path, fmt):
    df = load_results(run)
    back = read_openfast(write_openfast(df, tmp_path / f"r{fmt}"))
    assert list(back.columns) == list(df.columns)
    np.testing.assert_allclose(back.index.to_numpy(), df.index.to_numpy(), rtol=1e-6)
    assert back.attrs["units"] == df.attrs["units"]
    for c in df.columns:
        x = df[c].to_numpy()
        err = np.abs(back[c].to_numpy() - x).max()
        assert err <= _precision(fmt, x), (c, err)


@pytest.mark.parametrize("fmt", [".out", ".outb"])
def test_pcrunch_reads_openfast_names_and_our_statistics(run, tmp_path, fmt):
    df = load_results(run)
    path = write_openfast(df, tmp_path / f"r{fmt}")
    out = pcrunch.read(str(path))
    assert out.channels[0] == "Time"
    assert {"PtfmSurge", "PtfmSway", "PtfmHeave", "PtfmRoll", "PtfmPitch", "PtfmYaw",
            "Wave1Elev"} <= set(out.channels)  # fmt: skip
    assert out.units[out.channels.index("PtfmPitch")] == "deg"
    assert "hydro.flap1_angle" in out.channels  # no OpenFAST equivalent: ours, in rad
    assert out.num_timesteps == len(df)
    for ours in ("hydro.pitch", "hydro.z", "hydro.wave_elevation", "hydro.flap1_pto_power"):
        name, _, f = CHANNELS.get(ours, (ours, "", 1.0))
        x = df[ours].to_numpy() * f
        i = out.channels.index(name)
        tol = _precision(fmt, x)
        assert out.means[i] == pytest.approx(x.mean(), abs=tol), ours
        assert out.stddevs[i] == pytest.approx(x.std(), abs=2 * tol), ours
        assert out.maxima[i] == pytest.approx(x.max(), abs=tol), ours
        assert out.minima[i] == pytest.approx(x.min(), abs=tol), ours
    # the pitch in degrees is the platform's physical pitch: ~0.3 deg in H = 2 m, T = 8 s waves
    assert 0.1 < out.absmaxima[out.channels.index("PtfmPitch")] < 1.0


def _openfast_sample(name: str) -> Path:
    return Path(pcrunch.__file__).parent / "test" / "data" / name


def test_reads_a_genuine_openfast_run():
    """AOC_WSt (an OpenFAST certification test) as text and as binary: hexsim's reader agrees with
    pCrunch's and maps RotSpeed [rpm] to turbine.rotor_speed [rad/s]."""
    text, binary = _openfast_sample("AOC_WSt.out"), _openfast_sample("AOC_WSt.outb")
    if not text.is_file():
        pytest.skip("pCrunch's sample OpenFAST outputs are not installed")
    ref = pcrunch.read(str(binary))
    ours_b, ours_t = read_openfast(binary), read_openfast(text)
    rpm = ref.data[:, ref.channels.index("RotSpeed")]
    np.testing.assert_allclose(ours_b["turbine.rotor_speed"].to_numpy(), rpm * math.pi / 30)
    assert ours_b.attrs["units"]["turbine.rotor_speed"] == "rad/s"
    assert ours_b.attrs["units"]["RootMFlp3"] == "kN-m"  # no hexsim equivalent: kept as is
    np.testing.assert_allclose(ours_b.index.to_numpy(), ref.time)
    assert list(ours_t.columns) == list(ours_b.columns)
    # the same run in both formats: text keeps 4 digits (ES10.3E2), binary 1/65535 of the range
    for c in ("turbine.rotor_speed", "turbine.wind_hub", "RootMFlp3"):
        a, b = ours_t[c].to_numpy(), ours_b[c].to_numpy()
        assert np.abs(a - b).max() <= 5e-4 * np.abs(a).max() + np.ptp(a) / 65535, c


def test_cli_export_and_compare_with_the_exported_run(run, tmp_path, capsys):
    outb = tmp_path / "regular.outb"
    assert main(["export", str(run), "--out", str(outb)]) == 0
    assert main(["export", str(run), "--out", str(tmp_path / "regular.csv")]) == 0
    capsys.readouterr()
    assert main(["compare", str(run), str(outb)]) == 0  # equal within the format's precision
    assert (
        "0 of 6 summary figures and 0 of 52 channel statistics changed" in capsys.readouterr().out
    )
    assert main(["export", str(run), "--out", str(tmp_path / "r.xlsx")]) == 2
    assert "r.xlsx: export to .outb, .out" in capsys.readouterr().err
    bad = tmp_path / "bad.outb"
    bad.write_bytes(b"\x07\x00 not an OpenFAST file")
    assert main(["plot", str(bad)]) == 2
    assert "bad.outb: cannot read as an OpenFAST output" in capsys.readouterr().err
