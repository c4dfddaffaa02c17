"""Our platform as a general device FMU: ``hexsim device platform`` + ``hexsim device build``
give the device FMU (``hydro_fmu.device_slave``) with today's hydro FMU's variables (names,
causality, units, start values), and in the shipped SSP system in place of hydro.fmu it gives
today's results on baseline-0deg."""

import re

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


@pytest.fixture(scope="module")
def heavy_database(tmp_path_factory):
    """Another design's database: the baseline with its flaps 10 % heavier (mass matrices)."""
    import dataclasses

    from hydro_fmu.io.bemio import load_baseline, write_bemio_h5

    db = load_baseline()
    m = db.mass_matrices.copy()
    m[1:4] *= 1.1
    path = tmp_path_factory.mktemp("heavy") / "heavy_flaps.h5"
    return write_bemio_h5(dataclasses.replace(db, mass_matrices=m), path)


@pytest.mark.regression
def test_platform_device_fmu_has_todays_variables(fmus):
    """Every variable of today's hydro.fmu is in the device FMU with the same causality,
    variability, type, unit and start value; the FMU is the device slave's."""
    ssp, fmu = fmus
    today = {v.name: v for v in read_model_description(str(ssp.parent / "hydro.fmu"))
             .modelVariables}  # fmt: skip
    md = read_model_description(str(fmu))
    mine = {v.name: v for v in md.modelVariables}
    assert md.coSimulation.modelIdentifier != "hydro_slave"
    assert set(today) <= set(mine), set(today) - set(mine)
    for name in today:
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


def _simulate(fmu, inputs=None, **start):
    from fmpy import simulate_fmu

    sv = {"wave_kind": 2, "wave_height": 2.85, "wave_period": 10.04, "ramp_time": 10.0, **start}
    return simulate_fmu(str(fmu), stop_time=20.0, output_interval=0.02, start_values=sv,
                        input=inputs)  # fmt: skip


def _worst(a, b, units) -> tuple[float, str]:
    """The largest |a - b| over the outputs / the range of today's outputs of its unit (at
    least 1 kW for the powers), and its output."""
    cols = a.dtype.names[1:]
    span: dict[str, float] = {}
    for c in cols:
        span[units[c]] = max(span.get(units[c], 1e3 if units[c] == "W" else 0.0),
                             float(np.ptp(a[c])))  # fmt: skip
    rel = {c: float(np.abs(a[c] - b[c]).max()) / span[units[c]] for c in cols}
    worst = max(rel, key=rel.get)
    return rel[worst], worst


HEAVY = "<heavy flaps database>"  # replaced by the heavy_database file


@pytest.fixture(scope="module")
def todays_default(fmus):
    return _simulate(fmus[0].parent / "hydro.fmu")


@pytest.mark.regression
@pytest.mark.parametrize(
    "start",
    [
        {"pto_mode": 2, "pto_angle_1": 0.1, "pto_angle_2": -0.05, "pto_angle_3": 0.2},
        {"pto_mode": 1, "pto_angle_1": 0.3, "pto_angle_3": -0.1},
        pytest.param({"wave_kind": 1, "wave_period": 9.0, "wave_height": 2.0,
                      "pto_damping_1": 1e8, "pto_stiffness_2": 1e7, "pto_damping_2": 3e8,
                      "end_stops": False}, marks=pytest.mark.slow),
        pytest.param({"wave_gamma": 1.0, "wave_period_is_te": True, "viscous_drag": False},
                     marks=pytest.mark.slow),
        {"drag_ca": 0.5},
        {"drag_translation": 3e5, "drag_rotation": 1e9, "drag_flap": 1e8},
        {"radiation": 1},
        pytest.param({"database_file": HEAVY}, marks=pytest.mark.slow),  # 2 fits: 30 s
    ],
    ids=["pi-held", "locked", "regular-damping-no-stops", "pm-te-no-drag", "morison-ca",
         "quadratic-drag", "convolution", "database"],
)  # fmt: skip
def test_platform_device_fmu_options_as_todays(fmus, heavy_database, todays_default, start):
    """Today's options through FMPy, no inputs, 20 s: today's PI-held flaps (pto_mode 2), its
    locked flaps (pto_mode 1, at 0.3, 0, -0.1 rad: the lock's torque too), regular waves with
    given damping and stiffness and no end stops, Pierson-Moskowitz from Te without Morison
    drag, the Morison inertia correction Ca, today's per-DOF quadratic drag (RK4 steps), the
    radiation memory by convolution, another design's database (flaps 10 % heavier): every
    output within 1e-9 of the range of the outputs of its unit, at least 1 kW for the powers
    (the sway, roll, yaw of these head seas are round-off, ~1e-14, of either model; today's
    locked flaps drift by 1e-15 rad, their power by 6e-9 W); each option changes today's
    outputs by more than 1e-6 of that range (so the comparison is not of two defaults)."""
    ssp, fmu = fmus
    start = {k: str(heavy_database) if v == HEAVY else v for k, v in start.items()}
    a, b = _simulate(ssp.parent / "hydro.fmu", **start), _simulate(fmu, **start)
    units = {v.name: v.unit for v in read_model_description(str(fmu)).modelVariables}
    worst, where = _worst(a, b, units)
    assert worst <= 1e-9, where
    assert np.ptp(a["flap1_angle"]) > 1e-3 or np.ptp(a["flap1_pto_torque"]) > 1e6
    assert _worst(a, todays_default, units)[0] > 1e-6


@pytest.mark.regression
@pytest.mark.parametrize(
    "start",
    [{"wave_kind": 0, "pto_mode": 1, "pto_angle_1": float(np.radians(30.0))}, {},
     pytest.param({"hydrostatics": 2}, marks=pytest.mark.slow)],
    ids=["still-water-flap-30deg", "jonswap", "jonswap-every-stage"],
)  # fmt: skip
def test_platform_device_fmu_exact_hydrostatics_as_todays(fmus, start):
    """Today's exact hydrostatics (``hydrostatics`` 1: the design's prisms, Euler-angle rates,
    RK4 with the statics once per 0.02-s step), the device FMU on the prisms ``hexsim device
    platform`` writes, 20 s through FMPy: in still water with flap 1 locked at 30 deg (flaps 2,
    3 upright) and the mooring's pull at rest held (moor_Fz = -Q0_z), and in today's JONSWAP
    (free flaps, end stops; slow: with ``hydrostatics`` 2, exact at every RK4 stage): every
    output within 1e-9 of the range of today's outputs of its unit (measured 1e-13);
    hydrostatics 1 moves today's outputs by more than 1e-3 of that range against
    hydrostatics 0 (so the comparison is not of two defaults)."""
    from hexsim_common.signals import AERO_LOAD, MOOR_LOAD, names
    from hydro_fmu.io.bemio import load_baseline
    from hydro_fmu.timedomain.reduction import ReducedModel

    ssp, fmu = fmus
    start = {"hydrostatics": 1, **start}
    pull = -float(ReducedModel.from_database(load_baseline()).static_force[2])
    cols = ["time", *names(AERO_LOAD), *names(MOOR_LOAD)]
    inputs = np.zeros(2, dtype=[(c, float) for c in cols])
    inputs["time"], inputs["moor_Fz"] = (0.0, 20.0), pull
    units = {v.name: v.unit for v in read_model_description(str(fmu)).modelVariables}
    today = ssp.parent / "hydro.fmu"
    a, b = _simulate(today, inputs, **start), _simulate(fmu, inputs, **start)
    worst, where = _worst(a, b, units)
    moved, moved_where = _worst(a, _simulate(today, inputs, **{**start, "hydrostatics": 0}), units)
    print(f"{start}: device vs today {worst:.2e} of the range ({where}); hydrostatics 1 vs 0 "
          f"{moved:.3g} ({moved_where})")  # fmt: skip
    assert worst <= 1e-9, where
    assert moved > 1e-3


@pytest.mark.regression
@pytest.mark.parametrize(
    "start, message",
    [
        ({"pto_mode": 3}, "bad input: pto_mode: must be 0, 1 or 2, got 3"),
        ({"hydrostatics": 3}, "bad input: hydrostatics: must be 0, 1 or 2, got 3"),
        ({"radiation": 2}, "bad input: radiation: must be 0 or 1, got 2"),
        ({"drag_flap": -1.0}, "bad input: drag_flap: must be >= 0"),
        ({"database_file": "no_such.h5"}, "bad input: database_file: hydro database not "
         "found: no_such.h5"),
        ({"database_file": "OSWEC"}, "bad input: database_file: .*oswec_hydrodynamics.nc does "
         "not fit the bodies of device file .*device.toml"),
    ],
)  # fmt: skip
def test_platform_device_fmu_refuses_what_it_cannot_match(fmus, start, message):
    """A hydrostatics, PTO or radiation mode of none, a negative drag and a database that is
    missing or not the platform's (OSWEC's) are refused at initialisation, naming the parameter
    (and the files)."""
    from fmpy import simulate_fmu

    from hydro_fmu.device.file import DEVICES_DIR

    oswec = DEVICES_DIR / "oswec" / "oswec_hydrodynamics.nc"
    start = {k: str(oswec) if v == "OSWEC" else v for k, v in start.items()}

    logs = []
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(str(fmus[1]), stop_time=0.1, start_values=start,
                     logger=lambda *a: logs.append(a[-1].decode() if isinstance(a[-1], bytes)
                                                   else str(a[-1])))  # fmt: skip
    assert any(re.search(message, m) for m in logs), logs
