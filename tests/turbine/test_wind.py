"""Wind: the Veers/Kaimal generator against its targets, the TurbSim reader, steps, sampling."""

import math

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError
from turbine_fmu.turbine import Turbine, WindSetup
from turbine_fmu.wind import (
    generate_turbulence,
    iec_lengths,
    kaimal_spectrum,
    parse_steps,
    read_bts,
    step_value,
    write_bts,
)

U, TI, ZH = 11.4, 0.12, 90.0
BANDS = [(0.005, 0.02), (0.02, 0.05), (0.05, 0.1), (0.1, 0.2), (0.2, 0.5), (0.5, 1.0), (1.0, 2.0)]


@pytest.fixture(scope="module")
def fields():
    return [generate_turbulence(U, TI, ZH, seed, duration=1200.0) for seed in (1, 2, 3)]


def test_mean_and_turbulence_intensity(fields):
    for w in fields:
        hub = w.u[:, w.ny // 2, w.nz // 2]
        assert hub.mean() == pytest.approx(U, rel=1e-6)
        assert hub.std() / hub.mean() == pytest.approx(TI, rel=1e-6)  # scaled as TurbSim IEC
        # every grid point (not scaled individually) within 5 % of the target on average
        ti_all = w.u.reshape(w.nt, -1).std(axis=0).mean() / U
        assert ti_all == pytest.approx(TI, rel=0.05)


def test_spectrum_shape_is_kaimal(fields):
    w0 = fields[0]
    f = np.fft.rfftfreq(w0.nt, w0.dt)[1:]
    p = np.zeros(f.size)
    for w in fields:
        u = w.u.reshape(w.nt, -1)
        p += (2 * np.abs(np.fft.rfft(u - u.mean(axis=0), axis=0)[1:]) ** 2 / w.nt**2).mean(axis=1)
    lu, _ = iec_lengths(ZH)
    s = kaimal_spectrum(f, TI * U, U, lu)
    inside = (f >= BANDS[0][0]) & (f < BANDS[-1][1])
    for a, b in BANDS:
        m = (f >= a) & (f < b)
        realised = p[m].sum() / p[inside].sum()
        target = s[m].sum() / s[inside].sum()
        assert realised == pytest.approx(target, rel=0.05), (a, b)


def test_iec_coherence(fields):
    """Coherence of two points 17.5 m apart across the wind follows exp(-12 sqrt(...))."""
    w0 = fields[0]
    f = np.fft.rfftfreq(w0.nt, w0.dt)
    band = (f >= 0.01) & (f < 0.04)
    cross = s1 = s2 = 0.0
    for w in fields:
        for iz in range(w.nz):
            a = np.fft.rfft(w.u[:, 3, iz])[band]
            b = np.fft.rfft(w.u[:, 4, iz])[band]
            cross += np.sum((a * np.conj(b)).real)
            s1 += np.sum(np.abs(a) ** 2)
            s2 += np.sum(np.abs(b) ** 2)
    coh = cross / math.sqrt(s1 * s2)
    r = w0.dy
    _, lc = iec_lengths(ZH)
    fm = f[band].mean()
    target = math.exp(-12 * math.sqrt((fm * r / U) ** 2 + (0.12 * r / lc) ** 2))
    assert coh == pytest.approx(target, abs=0.06)


def test_bts_round_trip(fields, tmp_path):
    w = fields[0]
    path = write_bts(tmp_path / "w.bts", w, U, ZH)
    back, uhub, zhub = read_bts(path)
    assert (uhub, zhub) == pytest.approx((U, ZH), rel=1e-6)
    assert back.u.shape == w.u.shape
    quant = (w.u.max() - w.u.min()) / 65000
    np.testing.assert_allclose(back.u, w.u, atol=quant)
    assert back.z0 == pytest.approx(w.z0, rel=1e-6) and back.dy == pytest.approx(w.dy, rel=1e-6)


def test_bad_wind_inputs(tmp_path):
    with pytest.raises(HexsimInputError, match="wind_speed"):
        generate_turbulence(-1.0, 0.1, ZH, 1)
    with pytest.raises(HexsimInputError, match="wind_file"):
        read_bts(tmp_path / "missing.bts")
    (tmp_path / "junk.bts").write_bytes(b"\x00" * 10)
    with pytest.raises(HexsimInputError, match="wind_file"):
        read_bts(tmp_path / "junk.bts")
    with pytest.raises(HexsimInputError, match="wind_steps"):
        parse_steps("0:10, 5:-3")


def test_steps():
    st = parse_steps("100:14; 0:10")
    assert step_value(st, 99.9) == 10 and step_value(st, 100.0) == 14


def test_rotor_effective_wind_averages_the_field(tables, fields):
    """Sampled along the rotating blades, the rotor-effective wind is smoother than the hub wind
    (spatial averaging over the disc), with the same mean within 2 %."""
    tb = Turbine(tables, wind=WindSetup(kind=1, speed=U, field=fields[0], ref_height=ZH))
    hub, eff = [], []
    for _ in range(int(600 / 0.02)):
        tb.step(0.02)
        hub.append(tb.wind_hub)
        eff.append(tb.wind_eff / math.cos(math.radians(5.0)))
    hub, eff = np.array(hub), np.array(eff)
    assert eff.mean() == pytest.approx(hub.mean(), rel=0.02)
    assert eff.std() < 0.8 * hub.std()


def test_apparent_wind_includes_hub_motion(tables):
    tb = Turbine(tables, wind=WindSetup(speed=10.0))
    v0 = tb.wind_eff
    # surge 1 m/s downwind: the rotor sees 1 m/s less along its (tilted) axis
    tb.set_inputs([0.0] * 6 + [1.0] + [0.0] * 11)
    tb.evaluate()
    assert v0 - tb.wind_eff == pytest.approx(math.cos(math.radians(5.0)), rel=1e-9)
    # pitch rate 0.01 rad/s: the hub (90 m up) moves 0.9 m/s downwind
    tb.set_inputs([0.0] * 10 + [0.01] + [0.0] * 7)
    tb.evaluate()
    hub = tb.spec.hub_body
    expected = 0.01 * (hub[2] * math.cos(math.radians(5)) + hub[0] * math.sin(math.radians(5)))
    assert v0 - tb.wind_eff == pytest.approx(expected, rel=1e-9)


def test_wind_direction_projects_on_the_rotor_axis(tables):
    tb = Turbine(tables, wind=WindSetup(speed=10.0, direction=math.radians(60.0)))
    expected = 10.0 * math.cos(math.radians(60.0)) * math.cos(math.radians(5.0))
    assert tb.wind_eff == pytest.approx(expected, rel=1e-12)
