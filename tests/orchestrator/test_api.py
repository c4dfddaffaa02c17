"""The Python API: load a system, swap an FMU, set a scenario, run, read results."""

import shutil

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputErrors
from orchestrator import api

SCEN = """
name = "osc-api"
duration = 3.0
step = 0.01
algorithm = "jacobi"
[output]
variables = ["mass*.x"]
"""


def test_load_run_results(osc_ssp, tmp_path):
    system = api.load_system(osc_ssp)
    assert system.components == ["mass1", "mass2", "spring"]
    assert ("spring.F1", "mass1.F") in system.connections
    scen = api.parse_scenario(SCEN)
    scen.parameters["mass1.x0"] = 0.5
    res = api.run(system, scen, out=tmp_path / "a.h5")
    assert res.complete and res.outcome.n_steps == 300
    assert list(res.df.columns) == ["mass1.x", "mass2.x"]
    assert res.df["mass1.x"].iloc[0] == 0.5
    assert res.summary()["complete"] is True
    assert res.to_csv(tmp_path / "a.csv").is_file()
    again = api.open_result(tmp_path / "a.h5")
    np.testing.assert_array_equal(again.df.to_numpy(), res.df.to_numpy())


def test_swap_and_save(osc_ssp, test_fmus, tmp_path):
    system = api.load_system(osc_ssp)
    copy = shutil.copy(test_fmus["mass"], tmp_path / "other_mass.fmu")
    system.swap("mass2", copy)
    saved = system.save(tmp_path / "swapped.ssp")
    res = api.run(saved, api.parse_scenario(SCEN), out=tmp_path / "b.h5")
    ref = api.run(osc_ssp, api.parse_scenario(SCEN), out=tmp_path / "c.h5")
    np.testing.assert_allclose(res.df.to_numpy(), ref.df.to_numpy(), rtol=0, atol=1e-14)
    # an FMU with the wrong interface is refused with every problem listed
    system.swap("spring", test_fmus["mass"])
    with pytest.raises(HexsimInputErrors) as e:
        api.run(system, api.parse_scenario(SCEN), out=tmp_path / "d.h5")
    msg = str(e.value)
    assert "spring.x1" in msg and "spring.F1" in msg and "spring.kc" in msg
