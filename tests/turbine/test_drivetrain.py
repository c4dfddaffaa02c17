"""Drivetrain and generator against the NREL 5 MW definition (Jonkman et al. 2009,
NREL/TP-500-38060, Table 5-1 and section 7.2) and ROSCO's NREL 5 MW DISCON.IN (test data)."""

from pathlib import Path

import numpy as np
import pytest

from turbine_fmu.spec import TurbineSpec
from turbine_fmu.turbine import Turbine, WindSetup

pytestmark = pytest.mark.independent

# TP-500-38060: gearbox 97:1, generator efficiency 94.4 %, generator inertia about the HSS
# 534.116 kg m2, rotor inertia about the LSS 38,759,236 kg m2, drivetrain 43,784,725 kg m2
# (section 7.2), rated generator torque 43,093.55 N m
GEARBOX, ETA, J_GEN, J_ROTOR, J_TOTAL = 97.0, 0.944, 534.116, 38_759_236.0, 43_784_725.0
RATED_GEN_TORQUE = 43_093.55
DISCON = Path(__file__).resolve().parents[1] / "data/rosco_nrel5mw/DISCON.IN"


def _discon(key: str) -> float:
    for line in DISCON.read_text().splitlines():
        if "!" in line and line.split("!", 1)[1].split()[:1] == [key]:
            return float(line.split("!", 1)[0])
    raise KeyError(key)


def test_drivetrain_constants():
    s = TurbineSpec()
    assert (s.gearbox_ratio, s.generator_efficiency, s.generator_inertia) == (GEARBOX, ETA, J_GEN)
    assert J_ROTOR + GEARBOX**2 * J_GEN == pytest.approx(J_TOTAL, abs=10.0)  # the report's sum
    # ours is ROSCO's WE_Jtot (blades and hub from the public ElastoDyn files), 0.19 % under
    # the report's 43,784,725 kg m2
    assert s.drivetrain_inertia == pytest.approx(_discon("WE_Jtot"), rel=1e-7)
    assert s.drivetrain_inertia == pytest.approx(J_TOTAL, rel=2e-3)
    assert s.rated_generator_torque == pytest.approx(RATED_GEN_TORQUE, rel=1e-6)
    assert s.rated_generator_torque == pytest.approx(_discon("VS_RtTq"), rel=1e-5)
    assert ETA == pytest.approx(_discon("VS_GenEff") / 100)
    assert GEARBOX == _discon("WE_GearboxRatio")


def test_rotor_accelerates_by_the_torque_balance_and_the_generator_loses_5_6_percent(tables):
    """Through a 10 -> 14 m/s wind step, every step: J dOmega/dt = Q_aero - 97 T_gen with the
    report's inertia (to its 0.19 % difference), and P_elec = 0.944 T_gen Omega_gen."""
    dt = 0.02
    tb = Turbine(tables, wind=WindSetup(kind=3, steps=[(0.0, 10.0), (5.0, 14.0)]))
    net, acc, p_err = [], [], []
    for _ in range(int(20.0 / dt)):
        om0, q_aero = tb.rotor_speed, tb.q_aero
        tb.step(dt)
        net.append(q_aero - GEARBOX * tb.gen_torque)
        acc.append((tb.rotor_speed - om0) / dt)
        p_err.append(tb.power_elec - ETA * tb.gen_torque * tb.rotor_speed * GEARBOX)
    net, acc = np.array(net), np.array(acc)
    big = np.abs(net) > 0.1 * np.abs(net).max()  # the step's surplus torque, up to ~2 MN m
    assert np.abs(net).max() > 1e6 and big.sum() > 50
    np.testing.assert_allclose(net[big] / acc[big], J_TOTAL, rtol=2e-3)
    np.testing.assert_allclose(p_err, 0.0, atol=1e-9 * 5e6)
