"""Rotor-effective wind spectrum: the FMU's Kaimal + IEC coherence averaged over its sample points.

The turbine FMU's rotor-effective wind is u_eff = (sum_k r_k u_k^3 / sum_k r_k)^(1/3) over three
blades x radii r_k = (0.5, 0.7, 0.9) R (``turbine_fmu.turbine``); linearised, du_eff = sum_k w_k
du_k with w_k = r_k / sum r. The points keep their mutual distances as the rotor turns (same blade:
|r_j - r_k|; blades 120 deg apart: sqrt(r_j^2 + r_k^2 + r_j r_k)), so

    S_eff(f) = S_Kaimal(f) sum_jk w_j w_k coh(d_jk, f),
    coh(d, f) = exp(-12 sqrt((f d / U)^2 + (0.12 d / L_c)^2))

with the FMU's field definition (``turbine_fmu.wind``: IEC 61400-1 Kaimal, sigma = TI U at the
hub, L_u = L_c = 8.1 Lambda_1). Rotational sampling (energy moved to 1P, 3P) and the field grid's
bilinear interpolation are not modelled.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from turbine_fmu.wind import iec_lengths, kaimal_spectrum

Array = NDArray[np.float64]
BLADE_R = (0.5, 0.7, 0.9)  # as turbine_fmu.turbine._BLADE_R


def rotor_points(radius: float) -> tuple[Array, Array]:
    """(distances (9, 9) between the sample points, weights (9,))."""
    r = np.array([b * radius for _ in range(3) for b in BLADE_R])
    az = np.repeat(np.arange(3) * 2 * math.pi / 3, len(BLADE_R))
    y, z = r * np.sin(az), r * np.cos(az)
    d = np.hypot(y[:, None] - y[None, :], z[:, None] - z[None, :])
    return d, r / r.sum()


def rotor_wind_spectrum(
    omega: Array, mean: float, ti: float, hub_height: float, radius: float
) -> Array:
    """One-sided spectrum of du_eff per rad/s [(m/s)^2 s/rad] at the frequencies ``omega``."""
    f = np.asarray(omega, dtype=float) / (2 * math.pi)
    lu, lc = iec_lengths(hub_height)
    d, w = rotor_points(radius)
    coh = np.exp(-12 * np.sqrt((f[:, None, None] * d / mean) ** 2 + (0.12 * d / lc) ** 2))
    avg = np.einsum("j,wjk,k->w", w, coh, w)
    return kaimal_spectrum(f, ti * mean, mean, lu) * avg / (2 * math.pi)


def chaos_spectra(omega: Array, dw: Array, spectrum: Array, n_max: int = 6) -> list[Array]:
    """Per-cell weights (summing to 1) of the spectra of He_n(x(t)) for n = 2..n_max, x the
    unit-variance Gaussian process of ``spectrum``: the spectrum of rho(tau)^n (rho the
    normalised autocorrelation), by FFT on a uniform grid."""
    d = 0.001
    wu = np.arange(0.0, 4 * float(omega[-1]) + d, d)
    su = np.interp(wu, omega, spectrum, left=0.0, right=0.0)
    rho = np.fft.irfft(su.astype(complex), n=2 * (wu.size - 1))  # R(tau_j), up to a factor
    rho = rho / rho[0]
    out = []
    for n in range(2, n_max + 1):
        sn = np.fft.rfft(rho**n).real  # one-sided shape on wu
        sn = np.clip(sn, 0.0, None)
        cell = np.interp(omega, wu, sn) * dw
        out.append(cell / cell.sum() if cell.sum() > 0 else cell)
    return out
