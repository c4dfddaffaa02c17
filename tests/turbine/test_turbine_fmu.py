"""turbine.fmu: builds, validates, runs standalone under fmpy, and fails cleanly on bad input."""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from turbine_fmu.build import build_turbine_fmu

INPUTS = "x y z roll pitch yaw vx vy vz wx wy wz ax ay az alphax alphay alphaz".split()
OUTPUTS = (
    "Fx Fy Fz Mx My Mz rotor_speed gen_torque blade_pitch power_elec thrust wind_hub "
    "wind_rotor_effective tower_base_moment tower_base_stress turbine_state"
).split()


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return str(build_turbine_fmu(tmp_path_factory.mktemp("fmu") / "turbine.fmu"))


def _inp(**over):
    dt = [("time", float)] + [(n, float) for n in INPUTS]
    a = np.zeros(2, dtype=dt)
    a["time"] = [0.0, 1000.0]
    for k, v in over.items():
        a[k] = v
    return a


def _run(fmu, stop=20.0, start=None, inp=None):
    messages = []
    r = simulate_fmu(
        fmu,
        stop_time=stop,
        output_interval=0.02,
        start_values=start or {},
        input=inp if inp is not None else _inp(),
        output=OUTPUTS,
        logger=lambda *a: messages.append(a[-1].decode()),
        debug_logging=True,
    )
    return r, messages


def test_validates_with_interface_names(fmu):
    assert validate_fmu(fmu) == []
    md = read_model_description(fmu)
    vars_ = {v.name: v for v in md.modelVariables}
    for n in INPUTS:
        assert vars_[n].causality == "input"
    for n in OUTPUTS:
        assert vars_[n].causality == "output"
    for n in ("wind_kind", "wind_speed", "turbulence_intensity", "wind_seed", "wind_direction",
              "wind_file"):  # fmt: skip
        assert vars_[n].causality == "parameter"
    assert vars_["tower_base_stress"].unit == "Pa" and vars_["My"].unit == "N.m"


def test_standalone_steady_run(fmu):
    r, _ = _run(fmu, 30.0, {"wind_speed": 15.0})
    assert r["time"][-1] == pytest.approx(30.0)
    assert r["power_elec"][-1] == pytest.approx(5.0e6, rel=0.01)
    assert r["rotor_speed"][-1] == pytest.approx(12.1 * np.pi / 30, rel=0.02)
    # rotor thrust along the tilted shaft plus the tower's drag, 0.5 rho Cd U^2 L (D_b + D_t) / 2
    from turbine_fmu.spec import TurbineSpec

    s = TurbineSpec()
    area = (s.tower_top - s.tower_base) * (s.tower_base_diameter + s.tower_top_diameter) / 2
    drag = 0.5 * s.rho_air * s.tower_drag_coefficient * 15.0**2 * area
    assert r["Fx"][-1] == pytest.approx(r["thrust"][-1] * np.cos(np.radians(5)) + drag, rel=1e-9)
    assert r["turbine_state"][-1] == 1.0  # producing


def _hub_series(field, times, hub_z):
    return np.array([field.sample(*field.frame_weights(t), 0.0, hub_z) for t in times])


@pytest.mark.regression
def test_standalone_turbulent_run(fmu):
    """The FMU's hub wind is the generated field's (seed 1, 1200 s, the slave's defaults) at the
    hub, 90.0 m up; sampled along the blades the rotor-effective wind is smoother."""
    from turbine_fmu.spec import TurbineSpec
    from turbine_fmu.wind import generate_turbulence

    r, _ = _run(fmu, 60.0, {"wind_kind": 1, "wind_speed": 11.4, "turbulence_intensity": 0.1})
    assert r["time"][-1] == pytest.approx(60.0)
    hub_z = TurbineSpec().hub_body[2]
    field = generate_turbulence(11.4, 0.1, hub_z, 1, duration=1200.0)
    np.testing.assert_allclose(r["wind_hub"], _hub_series(field, r["time"], hub_z), atol=1e-9)
    assert r["wind_hub"].std() > 0.3
    assert r["wind_rotor_effective"].std() < 0.8 * r["wind_hub"].std()
    assert 1e6 < r["power_elec"].mean() < 5.1e6


@pytest.mark.regression
def test_wind_from_bts_file(fmu, tmp_path):
    """The FMU's hub wind is the .bts file's field at the hub (the file's own hub height)."""
    from turbine_fmu.wind import generate_turbulence, read_bts, write_bts

    w = generate_turbulence(14.0, 0.08, 90.0, 5, duration=120.0)
    path = write_bts(tmp_path / "w.bts", w, 14.0, 90.0)
    r, _ = _run(fmu, 20.0, {"wind_kind": 2, "wind_file": str(path)})
    assert r["time"][-1] == pytest.approx(20.0)
    field, _, zhub = read_bts(path)
    np.testing.assert_allclose(r["wind_hub"], _hub_series(field, r["time"], zhub), atol=1e-6)
    assert r["wind_hub"].mean() == pytest.approx(14.0, rel=0.1)


@pytest.mark.parametrize(
    "start, text",
    [
        ({"wind_speed": -3.0}, "wind_speed: must be >= 0"),
        ({"wind_speed": float("nan")}, "wind_speed: must be finite"),
        ({"table_file": "/nonexistent/Cp_Ct_Cq.txt"}, "table_file: file not found"),
        (
            {"controller_kind": 1, "discon_library": "/nonexistent/libdiscon.so"},
            "discon_library: file not found",
        ),  # fmt: skip
        ({"wind_kind": 2, "wind_file": "/nonexistent.bts"}, "wind_file: file not found"),
    ],
)
def test_bad_parameters_are_logged_host_lives(fmu, start, text):
    messages = []
    try:
        r = simulate_fmu(
            fmu,
            stop_time=1.0,
            output_interval=0.02,
            start_values=start,
            input=_inp(),
            logger=lambda *a: messages.append(a[-1].decode()),
            debug_logging=True,
        )
    except Exception:  # noqa: BLE001 - fmpy may raise on the failed initialisation
        r = None
    assert r is None or len(r) == 0 or r["time"][-1] < 1.0  # the run did not go on
    assert any(text in m for m in messages), messages


def test_nan_pose_stops_the_run_with_a_message(fmu):
    from fmpy.fmi1 import FMICallException

    messages = []
    with pytest.raises(FMICallException, match="status 3"):  # fmi2Error; the host lives
        simulate_fmu(fmu, stop_time=5.0, output_interval=0.02, input=_inp(pitch=np.nan),
                     logger=lambda *a: messages.append(a[-1].decode()))  # fmt: skip
    assert any("pitch: must be finite" in m for m in messages)
