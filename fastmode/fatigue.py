"""Damage-equivalent loads (DEL): rainflow counting in the time domain, Dirlik in the frequency
domain, with the Woehler exponent m as a parameter.

DEL over N_eq equivalent cycles (default 1 Hz over the duration T, N_eq = T): DEL = (sum_i n_i
S_i^m / N_eq)^(1/m), S_i the rainflow ranges. Time domain: the rainflow ranges of ``fatpack``
(four-point counting on reversals classified into k levels, the residue closed by a second pass
(full cycles); kept on PyPI, numpy-only,
its S-N curve classes follow Eurocode 3 / DNV), ``fatpack.find_rainflow_ranges``.
Frequency domain: Dirlik's (1985) empirical range density from the spectral moments m0, m1, m2,
m4 (the form of Bishop & Sherratt; Halfpenny 1999), E[S^m] integrated numerically, with the
expected number of peaks nu_p T.

Default exponents (both in the summary): m = 3, welded steel tower details in air, DNV-RP-C203
(2016) S-N curves for N < 1e7; m = 4, the value common in NREL tower DELs (e.g. the NREL 5 MW
and RAFT/WEIS studies) -- ``WOEHLER_TOWER = 4`` is the summary's headline value; the hinge torques
use m = 3 (welded steel, DNV-RP-C203).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
WOEHLER_TOWER = 4.0
WOEHLER_WELDED = 3.0


def rainflow_del(signal: Array, m: float, duration: float, n_eq: float | None = None) -> float:
    """DEL of a time series by rainflow counting (fatpack), N_eq = ``n_eq`` or the duration [s]
    (1 Hz equivalent cycles)."""
    import fatpack

    x = np.asarray(signal, dtype=float)
    if x.size < 3 or np.ptp(x) == 0:
        return 0.0
    ranges = fatpack.find_rainflow_ranges(x, k=2048)
    n = duration if n_eq is None else n_eq
    return float((np.sum(ranges**m) / n) ** (1.0 / m))


def dirlik_range_pdf(s: Array, m0: float, m1: float, m2: float, m4: float) -> Array:
    """Dirlik's probability density of rainflow ranges s (range, not amplitude)."""
    xm = m1 / m0 * math.sqrt(m2 / m4)
    gam = m2 / math.sqrt(m0 * m4)
    d1 = 2 * (xm - gam**2) / (1 + gam**2)
    r = (gam - xm - d1**2) / (1 - gam - d1 + d1**2)
    d2 = (1 - gam - d1 + d1**2) / (1 - r)
    d3 = 1 - d1 - d2
    q = 1.25 * (gam - d3 - d2 * r) / d1
    z = np.asarray(s, dtype=float) / (2 * math.sqrt(m0))
    p = (
        d1 / q * np.exp(-z / q) + d2 * z / r**2 * np.exp(-(z**2) / (2 * r**2))
        + d3 * z * np.exp(-(z**2) / 2)
    ) / (2 * math.sqrt(m0))  # fmt: skip
    return p


def dirlik_del(
    omega: Array, spectrum: Array, m: float, duration: float, n_eq: float | None = None
) -> float:
    """DEL from a one-sided spectrum S(w) [unit^2 s/rad] on the grid ``omega`` (trapezoid)."""
    w = np.asarray(omega, dtype=float)
    s = np.asarray(spectrum, dtype=float)
    mom = [float(np.trapezoid(w**k * s, w)) for k in (0, 1, 2, 4)]
    m0, m1, m2, m4 = mom
    if m0 <= 0 or m4 <= 0:
        return 0.0
    nu_p = math.sqrt(m4 / m2) / (2 * math.pi)  # peaks per second
    sig = math.sqrt(m0)
    x = np.linspace(0.0, 12 * sig, 4001)
    es = float(np.trapezoid(x**m * dirlik_range_pdf(x, m0, m1, m2, m4), x))
    n = duration if n_eq is None else n_eq
    return float((nu_p * duration * es / n) ** (1.0 / m))
