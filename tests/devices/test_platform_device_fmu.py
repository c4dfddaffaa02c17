"""Our platform as a general device FMU: ``hexsim device platform`` + ``hexsim device build``
give the device FMU (``hydro_fmu.device_slave``) with today's hydro FMU's variables (names,
causality, units, start values), and in the shipped SSP system in place of hydro.fmu it gives
today's results on baseline-0deg."""

import numpy as np
import pytest
from fmpy import read_model_description

from orchestrator import api
from orchestrator import hexplatform as hx


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    from orchestrator.cli import main

    try:
        ssp = hx.ensure_built(hx.default_fmus_dir())
    except Exception as exc:  # noqa: BLE001 - the FMUs are other issues' work in progress
        pytest.skip(f"the three FMUs cannot be built: {exc}")
    d = tmp_path_factory.mktemp("platform_device")
    assert main(["device", "platform", "--out", str(d / "platform.toml")]) == 0
    assert main(["device", "build", str(d / "platform.toml"), "--out", str(d / "p.fmu")]) == 0
    return ssp, d / "p.fmu"


# today's parameters the device FMU has not (a scenario setting one is refused by the master,
# naming it): Morison Ca, per-DOF quadratic drag, full convolution, another database
NOT_IN_DEVICE = {"database_file", "drag_ca", "drag_flap", "drag_rotation", "drag_translation",
                 "radiation"}  # fmt: skip


@pytest.mark.regression
def test_platform_device_fmu_has_todays_variables(fmus):
    """Every variable of today's hydro.fmu but NOT_IN_DEVICE is in the device FMU with the same
    causality, variability, type, unit and start value; the FMU is the device slave's."""
    ssp, fmu = fmus
    today = {v.name: v for v in read_model_description(str(ssp.parent / "hydro.fmu"))
             .modelVariables}  # fmt: skip
    md = read_model_description(str(fmu))
    mine = {v.name: v for v in md.modelVariables}
    assert md.coSimulation.modelIdentifier != "hydro_slave"
    assert set(today) - set(mine) == NOT_IN_DEVICE
    for name in set(today) - NOT_IN_DEVICE:
        a, b = today[name], mine[name]
        for key in ("causality", "variability", "type", "unit", "start"):
            assert getattr(a, key) == getattr(b, key), (name, key)


@pytest.mark.regression
def test_platform_device_fmu_in_the_ssp_gives_todays_baseline(fmus, tmp_path):
    """60 s of baseline-0deg (JONSWAP, turbulent wind, mooring; step 0.02 s) through the SSP
    system with today's hydro.fmu and with the device FMU swapped in: every recorded variable of
    the three FMUs within 1e-9 of its range (the hydro outputs, the turbine and mooring fed by
    them)."""
    ssp, fmu = fmus
    runs = {}
    for name, hydro in (("today", None), ("device", fmu)):
        system = api.load_system(ssp)
        if hydro is not None:
            system.swap("hydro", hydro)
        scen = api.load_scenario("baseline-0deg", duration=60.0)
        res = api.run(system, scen, out=tmp_path / f"{name}.h5")
        assert res.outcome.error is None and res.complete
        runs[name] = res.df
    a, b = runs["today"], runs["device"]
    common = [c for c in a.columns if c in b.columns and a[c].dtype.kind == "f"]
    assert len(common) > 50 and {"hydro.flap1_angle", "hydro.ax", "turbine.power_elec"} <= set(
        common
    )
    worst = {}
    for c in common:
        x, y = a[c].to_numpy(), b[c].to_numpy()
        span = float(np.ptp(x)) or max(float(np.abs(x).max()), 1e-300)
        worst[c] = float(np.abs(x - y).max()) / span
    bad = {c: w for c, w in worst.items() if not w <= 1e-9}
    print(f"{len(common)} columns, worst {max(worst.values()):.2e} of the range "
          f"({max(worst, key=worst.get)})")  # fmt: skip
    assert not bad, bad
    assert np.ptp(a["hydro.flap1_angle"].to_numpy()) > 0.05
