"""DELs: rainflow (fatpack) on signals with a known count, and Dirlik against rainflow on long
Gaussian signals. Literature: Dirlik's damage is within about +-10-15 % of rainflow counting on
Gaussian processes of any bandwidth (Bishop & Sherratt 1989; Halfpenny 1999; Mrsnik, Slavic &
Boltezar, Int. J. Fatigue 47, 2013, where Dirlik is among the most accurate methods); the DEL is
the m-th root of the damage, so +-15 % damage is +-4 % (m = 3) and +-3.6 % (m = 4) in DEL. We
assert 5 % on the DEL (the finite record adds its own scatter, ~1-2 % here)."""

from __future__ import annotations

import numpy as np
import pytest

from fastmode.fatigue import dirlik_del, rainflow_del

pytestmark = pytest.mark.independent  # tests/kinds.toml's kinds


def test_rainflow_two_block_sine():
    """10 cycles of range 2, then 20 cycles of range 4: DEL^m = (10 2^m + 20 4^m) / N."""
    t1 = np.linspace(0, 10, 10 * 200, endpoint=False)
    t2 = np.linspace(0, 20, 20 * 200, endpoint=False)
    x = np.r_[np.sin(2 * np.pi * t1), 2 * np.sin(2 * np.pi * t2), 0.0]
    for m in (3.0, 4.0):
        expected = ((10 * 2**m + 20 * 4**m) / 30.0) ** (1 / m)
        assert rainflow_del(x, m, duration=30.0) == pytest.approx(expected, rel=0.01)


def test_rainflow_constant_signal_is_zero():
    assert rainflow_del(np.ones(100), 3.0, 10.0) == 0.0


def _gaussian(omega, spec, dt, n, seed):
    """A Gaussian record of one-sided spectrum S(w) by random phases (inverse FFT)."""
    rng = np.random.default_rng(seed)
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    s = np.interp(w, omega, spec, left=0.0, right=0.0)
    dw = w[1] - w[0]
    c = np.sqrt(2 * s * dw) / 2 * np.exp(2j * np.pi * rng.random(w.size)) * n
    return np.fft.irfft(c, n)


@pytest.mark.parametrize(
    "kind",
    ["narrow", "broad"],
)
def test_dirlik_against_rainflow(kind):
    w = np.linspace(0.01, 6.0, 6000)
    if kind == "narrow":  # a lightly damped oscillator (zeta 0.03) under white noise
        wn, z = 1.0, 0.03
        s = 1.0 / ((wn**2 - w**2) ** 2 + (2 * z * wn * w) ** 2)
    else:  # a wave-frequency peak on a flat band to 4 rad/s: irregularity factor ~0.6
        s = np.exp(-0.5 * ((w - 0.5) / 0.05) ** 2) + 0.1 * (w < 4.0)
    dt, n = 0.1, 2**20  # 29 h of record
    x = _gaussian(w, s, dt, n, seed=7)
    dur = n * dt
    for m in (3.0, 4.0):
        rf = rainflow_del(x, m, dur)
        dk = dirlik_del(w, s, m, dur)
        assert dk == pytest.approx(rf, rel=0.05), (kind, m, dk / rf)
