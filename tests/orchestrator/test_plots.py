"""``hexsim plot``: default panels with units read back from the figure; PSD of regular waves."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.cli import main
from orchestrator.plots import plot_result
from orchestrator.results import ResultWriter, load_results
from tests.orchestrator.regular_wave_runs import write_regular_wave_run

BASELINE_UNITS = {
    "hydro.x": "m", "hydro.y": "m", "hydro.z": "m",
    "hydro.roll": "rad", "hydro.pitch": "rad", "hydro.yaw": "rad",
    "hydro.wave_elevation": "m",
    "hydro.flap1_angle": "rad", "hydro.flap2_angle": "rad", "hydro.flap3_angle": "rad",
    "hydro.flap1_pto_power": "W", "hydro.flap2_pto_power": "W", "hydro.flap3_pto_power": "W",
    "turbine.power_elec": "W", "turbine.rotor_speed": "rad/s", "turbine.blade_pitch": "rad",
    "turbine.tower_base_stress": "Pa",
    "mooring.tension1": "N", "mooring.tension2": "N", "mooring.tension3": "N",
}  # fmt: skip
# panel y label -> the variables it must show
EXPECTED = {
    "wave elevation [m]": ["hydro.wave_elevation"],
    "platform translation [m]": ["hydro.x", "hydro.y", "hydro.z"],
    "platform rotation [deg]": ["hydro.roll", "hydro.pitch", "hydro.yaw"],
    "flap angle [deg]": ["hydro.flap1_angle", "hydro.flap2_angle", "hydro.flap3_angle"],
    "PTO power [kW]": ["hydro.flap1_pto_power", "hydro.flap2_pto_power", "hydro.flap3_pto_power"],
    "turbine power [kW]": ["turbine.power_elec"],
    "rotor speed [rpm]": ["turbine.rotor_speed"],
    "blade pitch [deg]": ["turbine.blade_pitch"],
    "tower base stress [MPa]": ["turbine.tower_base_stress"],
    "mooring tension [kN]": ["mooring.tension1", "mooring.tension2", "mooring.tension3"],
}


@pytest.fixture(scope="module")
def baseline_like(tmp_path_factory):
    """A result with every variable of the default panels (a baseline run's names and units)."""
    path = tmp_path_factory.mktemp("plot") / "baseline-0deg.h5"
    t = np.arange(0.0, 60.0 + 1e-9, 0.05)
    amp = {"hydro.pitch": math.radians(4.4), "turbine.rotor_speed": 12.1 * math.pi / 30}
    names = list(BASELINE_UNITS)
    meta = {"scenario_name": "baseline-0deg", "start_values": {"hydro": {"ramp_time": 10.0}}}
    w = ResultWriter(path, names, BASELINE_UNITS, {}, meta)
    for k in range(t.size):
        w.append([t[k], *(amp.get(n, 1.0) * np.sin(0.5 * t[k]) for n in names)])
    w.close(True)
    return path


def test_default_panels_name_their_variables_and_units(baseline_like):
    fig = plot_result(load_results(baseline_like))
    axes = [ax for ax in fig.axes if ax.get_ylabel()]
    shown = {ax.get_ylabel(): [ln.get_label() for ln in ax.get_lines()] for ax in axes}
    assert shown == EXPECTED
    assert axes[0].get_ylabel() == "wave elevation [m]"  # the waves above the responses
    by_label = {ax.get_ylabel(): ax for ax in axes}
    pitch = next(
        ln
        for ln in by_label["platform rotation [deg]"].get_lines()
        if ln.get_label() == "hydro.pitch"
    )
    assert np.abs(pitch.get_ydata()).max() == pytest.approx(4.4, rel=1e-3)  # radians shown in deg
    rotor = by_label["rotor speed [rpm]"].get_lines()[0]
    assert np.abs(rotor.get_ydata()).max() == pytest.approx(12.1, rel=1e-3)
    assert by_label["mooring tension [kN]"].get_lines()[0].get_ydata().max() == pytest.approx(
        1e-3, rel=1e-3
    )


@pytest.fixture(scope="module")
def regular_run(tmp_path_factory):
    return write_regular_wave_run(
        tmp_path_factory.mktemp("reg") / "regular.h5", 2.0, 8.0, duration=340.0, ramp=20.0
    )  # 320 s after the ramp: Welch segments of 160 s = 20 periods, 1/T on the frequency grid


def test_psd_of_a_regular_wave_run_peaks_at_the_wave_frequency(regular_run):
    """The baseline hydro model in H = 2 m, T = 8 s waves: every response's PSD peaks at 1/T.

    Independent figures: the wave frequency 1/T, and Parseval for a sine: the area under the wave
    elevation's PSD is its variance (H/2)^2 / 2 = H^2 / 8.
    """
    names = ["hydro.z", "hydro.pitch", "hydro.flap1_angle", "hydro.flap2_angle"]
    fig = plot_result(load_results(regular_run), names, with_psd=True)
    psd_axes = [ax for ax in fig.axes if ax.get_ylabel().startswith("PSD")]
    assert [ax.get_ylabel() for ax in psd_axes] == [
        "PSD [m^2/Hz]",
        "PSD [m^2/Hz]",
        "PSD [deg^2/Hz]",
    ]
    seen = []
    for ax in psd_axes:
        for line in ax.get_lines():
            f, s = line.get_xdata(), line.get_ydata()
            df = f[1] - f[0]
            assert df < 0.01
            assert f[np.argmax(s)] == pytest.approx(1 / 8.0, abs=df / 2), line.get_label()
            seen.append(line.get_label())
    assert seen == ["hydro.wave_elevation", *names]
    eta = psd_axes[0].get_lines()[0]
    f, s = eta.get_xdata(), eta.get_ydata()
    assert np.sum(s) * (f[1] - f[0]) == pytest.approx(2.0**2 / 8, rel=0.02)


def test_cli_plot_png_and_html(baseline_like, tmp_path, capsys):
    assert (
        main(["plot", str(baseline_like), "hydro.flap?_angle", "--out", str(tmp_path / "a.png")])
        == 0
    )
    assert (tmp_path / "a.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["plot", str(baseline_like), "--psd", "--out", str(tmp_path / "a.html")]) == 0
    html = (tmp_path / "a.html").read_text()
    assert "<svg" in html and "hydro.pitch" in html  # text kept as text in the SVG
    html5lib = pytest.importorskip("html5lib")
    html5lib.HTMLParser(strict=True).parse(html)  # well formed (raises on a parse error)


def test_cli_plot_bad_input_names_it(baseline_like, tmp_path, capsys):
    assert main(["plot", str(baseline_like), "hydro.nothing*"]) == 2
    assert "hydro.nothing*: no such variable" in capsys.readouterr().err
    assert main(["plot", str(tmp_path / "missing.h5")]) == 2
    assert "missing.h5: no such result file" in capsys.readouterr().err
    assert main(["plot", str(baseline_like), "--out", str(tmp_path / "a.jpg")]) == 2
    assert "a.jpg: output must end in" in capsys.readouterr().err


@pytest.mark.slow
def test_default_panels_of_a_real_coupled_baseline_run(tmp_path):
    """The three FMUs coupled (baseline-0deg, 60 s): the names and units the FMUs declare fill
    every default panel."""
    from orchestrator import hexplatform as hx
    from orchestrator.runner import run_scenario
    from orchestrator.scenarios import load_scenario

    try:
        system = hx.build_all(tmp_path / "fmus")
    except Exception as exc:  # noqa: BLE001 - an FMU that cannot be built is another issue's
        pytest.skip(f"the three FMUs cannot be built: {exc}")
    out = tmp_path / "baseline.h5"
    assert run_scenario(load_scenario("baseline-0deg", duration=60.0), out, system=system).complete
    fig = plot_result(load_results(out))
    axes = [ax for ax in fig.axes if ax.get_ylabel()]
    assert {ax.get_ylabel(): [ln.get_label() for ln in ax.get_lines()] for ax in axes} == EXPECTED


def test_a_partial_result_is_plotted_and_said_to_be(tmp_path):
    w = ResultWriter(tmp_path / "p.h5", ["hydro.pitch"], {"hydro.pitch": "rad"}, {}, {})
    for k in range(50):
        w.append([0.1 * k, 0.01 * k])
    w.close(False, "hydro: diverging")
    fig = plot_result(load_results(tmp_path / "p.h5"))
    assert "INCOMPLETE: hydro: diverging" in fig._suptitle.get_text()
    assert (
        fig.axes[0].get_ylabel() == "platform rotation [deg]"
        and len(fig.axes[0].get_lines()[0].get_xdata()) == 50
    )
