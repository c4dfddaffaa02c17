"""Spectral statistics of a linear response: moments, standard deviation, expected maximum.

For a response Y(w) per unit input with variance weights w_k (S(w_k) dw_k of the input, or a^2/2
of one regular component), m_n = sum_k w_k^n |Y_k|^2 w_k. Expected largest peak of a zero-mean
Gaussian process over a duration T (Davenport 1964, narrow-band peaks at the zero-upcrossing
rate nu0 = sqrt(m2/m0) / 2 pi): E[max] = sigma (sqrt(2 ln(nu0 T)) + 0.5772 / sqrt(2 ln(nu0 T))).
A single regular component: its amplitude sqrt(2 m0).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
EULER_GAMMA = 0.5772156649


def moments(omega: Array, spectra: list[tuple[Array, Array]], orders=(0, 2)) -> dict[int, float]:
    """m_n of the sum of independent parts [(|Y|^2 (nw,), weights (nw,)), ...]."""
    out = {}
    for n in orders:
        out[n] = float(sum(np.sum(omega**n * y2 * w) for y2, w in spectra))
    return out


def expected_max(m0: float, m2: float, duration: float, regular: bool = False) -> float:
    """Expected largest excursion above the mean over ``duration`` [s] (see the docstring)."""
    if m0 <= 0:
        return 0.0
    sigma = math.sqrt(m0)
    if regular:
        return math.sqrt(2.0) * sigma
    nu_t = math.sqrt(m2 / m0) / (2 * math.pi) * duration
    if nu_t <= 1.0:
        return sigma
    k = math.sqrt(2.0 * math.log(nu_t))
    return sigma * (k + EULER_GAMMA / k)


def one_sided(omega: Array, spectra: list[tuple[Array, Array]], dw: Array) -> Array:
    """S(w) = sum |Y|^2 w_k / dw_k: the one-sided response spectrum [unit^2 s/rad]."""
    tot = sum(y2 * w for y2, w in spectra)
    return np.where(dw > 0, tot / np.where(dw > 0, dw, 1.0), 0.0)
