"""System.swap: a mooring FMU with only the interface's variables (docs/interfaces.md), written
as another team would (plain pythonfmu, linear springs), replaces ours and runs 60 s.

Its parameters come from our table linearised about the zero pose (loads F0 there, diagonal
stiffness by central differences), so in still water the platform must stay at rest as it does
with the table (test_integration: < 1 cm, < 0.1 deg), and every recorded load must be the
FMU's law applied to the recorded pose (Gauss-Seidel: the mooring sees hydro's new pose).
"""

import math

import numpy as np
import pytest

from orchestrator import api
from orchestrator import hexplatform as hx

from .typed_fmus import build_linear_mooring

POSE = ("x", "y", "z", "roll", "pitch", "yaw")
LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
STEPS = (0.5, 0.5, 0.1, 0.005, 0.005, 0.005)  # central-difference steps [m, rad]


@pytest.fixture(autouse=True)
def _hexsim_logs_reach_caplog(monkeypatch):
    import logging

    lg = logging.getLogger("hexsim")
    monkeypatch.setattr(lg, "propagate", True)
    monkeypatch.setattr(lg, "handlers", [])


def linearised_table():
    from mooring_fmu.interp import table_interpolator
    from mooring_fmu.table import DEFAULT_TABLE, load_table

    interp = table_interpolator(load_table(DEFAULT_TABLE))
    zero = interp([0.0] * 6)[0]
    params = {f"mooring.F0_{f}": float(zero[i]) for i, f in enumerate(LOADS)}
    for i, (q, d) in enumerate(zip(POSE, STEPS, strict=True)):
        plus, minus = [0.0] * 6, [0.0] * 6
        plus[i], minus[i] = d, -d
        params[f"mooring.k_{q}"] = float(-(interp(plus)[0][i] - interp(minus)[0][i]) / (2 * d))
    params["mooring.T0"] = float(np.mean(zero[6:9]))
    return params


def test_interface_only_mooring_replaces_ours(tmp_path, caplog):
    caplog.set_level("INFO", logger="hexsim")
    try:
        ssp = hx.ensure_built(hx.default_fmus_dir())
    except Exception as exc:  # noqa: BLE001 - the FMUs are other issues' work in progress
        pytest.skip(f"the three FMUs cannot be built: {exc}")
    fmu = build_linear_mooring(tmp_path / "linear_mooring.fmu")
    system = api.load_system(ssp)
    system.swap("mooring", fmu)
    # once, at the swap: our FMU's extra output is left out of the system
    assert "mooring.out_of_table" in caplog.text and "left out" in caplog.text
    scen = api.load_scenario("still-water", duration=60.0)
    params = linearised_table()
    assert params["mooring.k_x"] > 0 and params["mooring.k_z"] > 0
    scen.parameters.update(params)
    res = api.run(system, scen, out=tmp_path / "swapped.h5")
    assert res.outcome.error is None and res.complete and res.outcome.end_time == 60.0
    df = res.df
    assert "mooring.out_of_table" not in df and "mooring.tension1" in df
    for q, f in zip(POSE, LOADS, strict=True):  # the loads are the FMU's law of the pose
        want = params[f"mooring.F0_{f}"] - params[f"mooring.k_{q}"] * df[f"hydro.{q}"].to_numpy()
        np.testing.assert_allclose(df[f"mooring.{f}"].to_numpy(), want, rtol=1e-12, atol=1e-6)
    pose = df[[f"hydro.{q}" for q in POSE]].abs().to_numpy()
    assert pose[:, :3].max() < 0.01 and pose[:, 3:].max() < math.radians(0.1)
    # saved, the system is a valid SSP without the left-out connector
    saved = system.save(tmp_path / "swapped.ssp")
    again = api.load_system(saved)
    names = [k.name for k in again.description.component("mooring").connectors]
    assert "out_of_table" not in names and "Fx" in names


def test_swap_still_refuses_an_fmu_lacking_a_connected_variable(tmp_path):
    from hexsim_common.errors import HexsimInputError

    try:
        ssp = hx.ensure_built(hx.default_fmus_dir())
    except Exception as exc:  # noqa: BLE001
        pytest.skip(f"the three FMUs cannot be built: {exc}")
    system = api.load_system(ssp)
    system.swap("turbine", build_linear_mooring(tmp_path / "linear_mooring.fmu"))
    with pytest.raises(HexsimInputError) as err:
        api.run(system, api.load_scenario("still-water", duration=1.0), out=tmp_path / "x.h5")
    assert "turbine has no variable 'ax'" in str(err.value)  # a connected input: required
