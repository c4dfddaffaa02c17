"""The hydro step's fast paths agree with their plain forms (issue 12: the per-step cost).

- the excitation series' extra rows (the Morison drag's wave rows) are multiplied in the same
  product as the force rows: the same values as the separate products, and the product made
  again after a restored state is the one kept;
- the drag's pair magnitude |s_perp| by the pair-sum product equals sqrt(s1^2 + s2^2);
- the output buffer holds what ``out`` and ``output_values`` give, and a state saved by an
  earlier version (the published outputs as a 7-tuple) continues bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro_fmu.timedomain.dynamics import HydroDynamics
from hydro_fmu.timedomain.pto import PTOSettings
from hydro_fmu.timedomain.waves import ExcitationSeries, jonswap_waves, regular_waves

pytestmark = pytest.mark.regression


def test_extra_rows_share_the_excitation_product():
    waves = jonswap_waves(2.0, 9.0, n_components=50, seed=3, ramp_time=5.0)
    rng = np.random.default_rng(0)
    coeff = rng.standard_normal((9, 50)) + 1j * rng.standard_normal((9, 50))
    extra = rng.standard_normal((13, 50)) + 1j * rng.standard_normal((13, 50))
    plain, shared = ExcitationSeries(waves, coeff), ExcitationSeries(waves, coeff, extra)
    t, h = 3.0, 0.02
    for series in (plain, shared):
        series.at(t)
    for _ in range(40):  # through a resync
        f0, e0 = plain.at_next(t, h)
        f1, e1 = shared.at_next(t, h)
        t += h
        np.testing.assert_allclose(f1, f0, rtol=1e-13, atol=1e-13 * np.abs(f0).max())
        assert e1 == pytest.approx(e0, rel=1e-13, abs=1e-13)
        kept = shared.extra_at(t)
        np.testing.assert_allclose(kept, extra @ shared.phasor_at(t), rtol=1e-13)
    assert shared.extra_at(t + h) is None  # only at the phasors' time
    state = shared.get_state()
    fresh = ExcitationSeries(waves, coeff, extra)
    assert fresh.set_state(state)
    np.testing.assert_array_equal(fresh.extra_at(t), kept)


def test_pair_magnitude_is_the_root_of_the_summed_squares():
    from hydro_fmu.design.geometry import build_geometry
    from hydro_fmu.design.platform import baseline
    from hydro_fmu.timedomain.morison import MorisonDrag, drag_strips

    geo = build_geometry(baseline())
    strips = drag_strips(baseline(), 1025.0)
    drag = MorisonDrag(strips, geo.hinge_points, geo.hinge_axes, 1025.0)
    assert drag.np2 > 0
    u = np.random.default_rng(1).standard_normal(9)
    s = drag.relative_velocity(0.0, u)
    f = drag.strip_forces(0.0, u)
    n2 = drag.np2
    mag = np.repeat(np.hypot(s[:n2:2], s[1:n2:2]), 2)
    np.testing.assert_allclose(f[:n2], drag.c[:n2] * mag * s[:n2], rtol=1e-15)
    np.testing.assert_array_equal(f[n2:], drag.c[n2:] * np.abs(s[n2:]) * s[n2:])


@pytest.fixture(scope="module")
def dyn():
    from hydro_fmu.timedomain.reduction import ReducedModel
    from tests.hydro.test_dyn_database import small_system

    db, q0, c = small_system()
    model = ReducedModel.from_database(db, c, q0)
    pto = PTOSettings(damping=np.full(3, 1e5), stop_stiffness=np.full(3, 1e7))
    d = HydroDynamics(model, regular_waves(1.0, 7.0, 0.3, ramp_time=5.0), pto)
    d.run(10.0, 0.02, f_ext=np.r_[1e3, 0, 0, 0, 2e3, 0])
    return d


def test_output_buffer_holds_the_outputs(dyn):
    values = dyn.output_values()
    assert values == dyn.output_buffer[list(HydroDynamics.OUTPUT_INDEX)].tolist()
    o = dyn.out
    groups = [o[name][:n] if n > 1 else [o[name]] for name, n in HydroDynamics.OUTPUT_LAYOUT]
    assert values == np.concatenate(groups).tolist()
    assert len(values) == sum(n for _, n in HydroDynamics.OUTPUT_LAYOUT)


def test_earlier_versions_state_continues_bit_for_bit(dyn):
    st = dyn.get_state()
    f = np.r_[1e3, 0, 0, 0, 2e3, 0]
    ref = [dyn.step(dyn.t, 0.02, f) or dyn.output_values() for _ in range(50)]
    ob, fexc = st["pub"]
    n = 9
    o = st["out"]
    # the published outputs as the earlier version kept them: (X, acc, tau, power, eta, F, stop)
    old = dict(st, pub=(ob[: 2 * n + 3], ob[2 * n + 3 : 3 * n + 3], o["pto_torque"].tolist(),
                        o["pto_power"].tolist(), o["wave_elevation"], fexc,
                        o["stop_torque"].tolist()))  # fmt: skip
    for state in (st, old):
        dyn.set_state(state)
        again = [dyn.step(dyn.t, 0.02, f) or dyn.output_values() for _ in range(50)]
        assert again == ref
