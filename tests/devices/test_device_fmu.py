"""The device FMU (built from the shipped device files) in FMPy against the device's own
frequency-domain solution; variable names from the device file; bad input as FMI error."""

import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from hexsim_common.errors import HexsimInputErrors
from hydro_fmu.device.build import build_device_fmu, load_device_scenario
from hydro_fmu.device.model import build_device_model

H, DT, RAMP, END = 2.5, 0.1, 100.0, 300.0


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("device_fmus")
    return {name: build_device_fmu(name, d / f"{name}.fmu") for name in ("rm3", "oswec")}


def steady(res, name, period, cycles=20):
    t, y = res["time"], res[name]
    w = 2 * np.pi / period
    sel = t >= t[-1] - cycles * period - 1e-9
    tt, yy = t[sel], y[sel]
    return 2 * np.trapezoid(yy * np.exp(1j * w * tt), tt) / (tt[-1] - tt[0])


def simulate(fmu, period, **start):
    start = {
        "wave_kind": 1,
        "wave_height": H,
        "wave_period": period,
        "ramp_time": RAMP,
        "internal_step": DT,
        **start,
    }
    return simulate_fmu(str(fmu), stop_time=END, output_interval=DT, start_values=start)


def _close(td, fd, what):
    ratio, dphase = abs(td) / abs(fd), np.degrees(np.angle(td / fd))
    assert abs(ratio - 1) < 0.03 and abs(dphase) < 5, (what, ratio, dphase)


@pytest.mark.parametrize("period", [8.0])
def test_rm3_fmu_follows_the_frequency_domain(fmus, period):
    model = build_device_model("rm3")
    fd = model.response(2 * np.pi / period) * H / 2
    heave, rel = model.coordinate("spar_floating_heave"), model.coordinate("pto_position")
    res = simulate(fmus["rm3"], period)
    _close(steady(res, "float_z", period), fd[heave] + fd[rel], "float heave")
    _close(steady(res, "spar_z", period), fd[heave], "spar heave")
    _close(steady(res, "pto_position", period), fd[rel], "relative heave")
    # the PTO's outputs: force = -B v, power = B v^2
    v = res["pto_position_rate"]
    np.testing.assert_allclose(res["pto_force"], -1.2e6 * v, rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(res["pto_power"], 1.2e6 * v**2, rtol=1e-12, atol=1e-6)


@pytest.mark.parametrize("period", [8.0, 12.0])
def test_oswec_fmu_follows_the_frequency_domain(fmus, period):
    model = build_device_model("oswec")
    fd = model.response(2 * np.pi / period) * H / 2
    res = simulate(fmus["oswec"], period)
    _close(steady(res, "pto_angle", period), fd[0], "flap pitch")
    _close(steady(res, "flap_pitch", period), fd[0], "flap body pitch")


def test_oswec_fmu_pto_damping_parameter_and_bad_input(fmus):
    model = build_device_model("oswec")
    model.B_pto[0, 0] = 5e5
    fd = model.response(2 * np.pi / 8.0) * H / 2
    res = simulate(fmus["oswec"], 8.0, pto_damping=5e5)
    _close(steady(res, "pto_angle", 8.0), fd[0], "flap pitch, B = 5e5")
    messages = []
    try:
        r = simulate_fmu(
            str(fmus["oswec"]),
            stop_time=2.0,
            output_interval=DT,
            start_values={"wave_kind": 7},
            logger=lambda *a: messages.append(a[-1].decode()),
            debug_logging=True,
        )
        assert r["time"][-1] < 2.0
    except Exception:  # noqa: BLE001 - fmpy may raise when initialisation fails
        pass
    assert any("wave_kind" in m and "got 7" in m for m in messages), messages[-3:]


def test_builtin_device_scenarios():
    s = load_device_scenario("rm3-regular")
    assert (s["wave_height"], s["wave_period"], s["ramp"], s["duration"], s["step"]) == (
        2.5,
        8.0,
        100.0,
        200.0,
        0.1,
    )
    assert load_device_scenario("oswec-regular")["device"] == "oswec"


def test_bad_device_scenario(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('device = "rm3"\nwave_period = -1\nstep = 0.1\nsea = 1\n')
    with pytest.raises(HexsimInputErrors) as e:
        load_device_scenario(str(p))
    text = str(e.value)
    for k in ("sea: unknown key", "wave_height: missing", "duration: missing", "wave_period"):
        assert k in text


def test_fmus_validate_and_oswec_free_decay_through_the_fmu(fmus):
    """fmpy's validation passes; the flap released from 0.1 rad (``pto_angle_start``) swings
    with the damped period of the eigen-analysis (within 0.5 %)."""
    from fmpy.validation import validate_fmu

    for fmu in fmus.values():
        assert validate_fmu(str(fmu)) == []
        with zipfile.ZipFile(fmu) as z:  # its own bundle name, not hydro.fmu's
            assert "resources/_hexsim_device_fmu/device_slave.py" not in z.namelist()
            assert "resources/_hexsim_device_fmu/__init__.py" in z.namelist()
            assert not any(n.startswith("resources/_hexsim_hydro_fmu/") for n in z.namelist())
    res = simulate_fmu(
        str(fmus["oswec"]),
        stop_time=120.0,
        output_interval=DT,
        start_values={"pto_angle_start": 0.1, "internal_step": DT},
    )
    t, y = res["time"], res["pto_angle"]
    z = np.where((y[:-1] > 0) & (y[1:] <= 0))[0]
    tz = t[z] + DT * y[z] / (y[z] - y[z + 1])
    period = float(np.mean(np.diff(tz)[1:4]))
    t_d = build_device_model("oswec").damped_modes()[0][0]
    assert period == pytest.approx(t_d, rel=0.005)
    assert y[0] == pytest.approx(0.1)


@pytest.mark.regression
def test_device_scenario_writes_a_hexsim_result_file(fmus, tmp_path):
    """``hexsim run <device scenario>`` writes hexsim's HDF5 result format: every output as
    ``<device>.<name>`` with its unit, the scenario in the attributes, values as FMPy's."""
    from hydro_fmu.device.build import run_device_scenario
    from orchestrator.device_runs import run_device
    from orchestrator.results import is_result_file, load_results

    p = tmp_path / "short.toml"
    p.write_text(
        'device = "oswec"\nwave_height = 2.5\nwave_period = 8.0\nramp = 10.0\n'
        "duration = 20.0\nstep = 0.1\n"
    )
    out = tmp_path / "short.h5"
    assert run_device(str(p), fmu=str(fmus["oswec"]), out=str(out)) == 0
    assert is_result_file(out)
    df = load_results(out)
    assert df.attrs["meta"]["complete"] and df.attrs["meta"]["scenario_name"] == "short"
    assert df.attrs["units"]["oswec.flap_pitch"] == "rad"
    res = run_device_scenario(load_device_scenario(str(p)), fmus["oswec"])
    assert len(df) == len(res) == 201
    np.testing.assert_array_equal(df["oswec.pto_angle"].to_numpy(), res["pto_angle"])
    assert np.ptp(res["pto_angle"]) > 0.01


def test_fmu_joint_reactions(fmus):
    """With ``joint_reactions``: the sea-bed joint of OSWEC holds rho g V - m g of flap and base
    at rest, and the hinge's moment about its axis is the PTO torque in waves."""
    res = simulate(fmus["oswec"], 8.0, joint_reactions=True)
    db = build_device_model("oswec").db
    up = db.rho * db.g * db.displaced_volumes.sum() - (127000.0 + 999.0) * db.g
    assert res["base_fixed_reaction_Fz"][0] == pytest.approx(-up, rel=1e-12)
    tau = res["pto_force"]
    assert np.ptp(tau) > 1e3
    np.testing.assert_allclose(res["pto_reaction_My"], tau, atol=1e-5 * np.abs(tau).max())
    assert np.all(simulate(fmus["oswec"], 8.0)["pto_reaction_My"] == 0.0)  # off by default


def test_fmu_nonlinear_hydrostatics_parameter(fmus):
    """``hydrostatics`` = 1: the RM3 FMU with the meshes' exact hydrostatics follows the
    frequency-domain solution in small waves as the linear one does (H 0.2 m: the same 3 % /
    5 deg, measured 0.6 % / 0.03 deg; nonlinear vs linear FMU within 1 % of the range on the PTO
    and the float, measured 0.23 %, 0.20 %: the meshes' stiffness); a value other than 0 / 1 / 2
    is refused naming the parameter."""
    period, h = 8.0, 0.2
    start = {"wave_kind": 1, "wave_height": h, "wave_period": period, "ramp_time": 20.0,
             "internal_step": DT}  # fmt: skip
    lin = simulate_fmu(str(fmus["rm3"]), stop_time=100.0, output_interval=DT, start_values=start)
    nl = simulate_fmu(
        str(fmus["rm3"]), stop_time=100.0, output_interval=DT,
        start_values={**start, "hydrostatics": 1},
    )  # fmt: skip
    model = build_device_model("rm3")
    fd = model.response(2 * np.pi / period)[model.coordinate("pto_position")] * h / 2
    steady_nl = steady(nl, "pto_position", period, cycles=8)
    _close(steady_nl, fd, "relative heave, nonlinear hydrostatics")
    last = nl["time"] > 50.0
    for name in ("pto_position", "float_z"):
        span = np.ptp(nl[name][last])
        assert np.abs(nl[name][last] - lin[name][last]).max() < 0.01 * span, name
    messages = []
    try:
        r = simulate_fmu(
            str(fmus["rm3"]), stop_time=1.0, output_interval=DT, start_values={"hydrostatics": 3},
            logger=lambda *a: messages.append(a[-1].decode()), debug_logging=True,
        )  # fmt: skip
        assert r["time"][-1] < 1.0
    except Exception:  # noqa: BLE001 - fmpy may raise when initialisation fails
        pass
    assert any("hydrostatics" in m and "got 3" in m for m in messages), messages[-3:]
