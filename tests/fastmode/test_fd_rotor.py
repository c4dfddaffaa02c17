"""Fast mode's closed-loop rotor against the turbine FMU's own model (turbine_fmu.turbine, the
built-in controller, plain Python): a uniform wind U + a sin(w t) on a fixed platform, the
thrust's and electrical power's Fourier amplitude at w after the transient, against the
frequency-domain transfer functions at the mean wind. Above rated (16 m/s), where the
linearisation is valid: within 5 % in thrust, 10 % in power (the constant-power torque loop's
response is small, second order in a)."""

from __future__ import annotations

import numpy as np
import pytest

from fastmode.turbine import operating_point, rotor_response, turbine_setup


def _td_amplitudes(U: float, a: float, w: float, n_periods: int = 6):
    from turbine_fmu.controller import BuiltinController  # noqa: F401 (the model's own)
    from turbine_fmu.turbine import Turbine, WindSetup
    from turbine_fmu.wind import WindField

    tab, spec, params = turbine_setup({})
    period = 2 * np.pi / w
    dt = period / 1000
    nt = 1000
    t = np.arange(nt) * dt
    u = U + a * np.sin(w * t)
    field = WindField(np.repeat(np.repeat(u[:, None, None], 2, 1), 2, 2), dt, -200.0, 400.0,
                      -200.0, 600.0, periodic=True)  # fmt: skip
    tb = Turbine(tab, spec, WindSetup(kind=1, speed=U, field=field, ref_height=90.0), params)
    tb.set_inputs([0.0] * 18)
    h = period / 1000
    rec_t, rec_T, rec_P = [], [], []
    for k in range(n_periods * 1000):
        tb.step(h)
        if k >= (n_periods - 2) * 1000:
            rec_t.append(tb.t)
            rec_T.append(tb.thrust)
            rec_P.append(tb.power_elec)
    tt = np.array(rec_t)

    # u = Re(a i e^{-i w t}) = a sin(w t): the input phasor is i a (capytaine's convention)
    def amp(x):
        x = np.asarray(x) - np.mean(x)
        return 2.0 / len(x) * np.sum(x * np.exp(1j * w * tt))

    return amp(rec_T) / (1j * a), amp(rec_P) / (1j * a)


@pytest.mark.parametrize("w", [0.1, 0.3, 1.0])
def test_rotor_transfer_functions_above_rated(w):
    from turbine_fmu.controller import BuiltinController

    U = 16.0
    tab, spec, params = turbine_setup({})
    op = operating_point(tab, spec, BuiltinController(tab, spec, params), U)
    r = rotor_response(op, spec, params, np.array([w]))
    td_T, td_P = _td_amplitudes(U, 0.2, w)
    assert abs(r.thrust_v[0]) == pytest.approx(abs(td_T), rel=0.05)
    assert abs(r.power_v[0]) == pytest.approx(abs(td_P), rel=0.10, abs=2e3)
