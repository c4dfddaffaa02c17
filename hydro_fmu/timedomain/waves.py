"""Incident waves: elevation at the origin and the wave excitation force, as sums of components.

Every sea is a set of N linear components with angular frequencies w_k [rad/s] and complex
amplitudes a_k [m] at the origin, all travelling toward one heading beta [rad] (counter-clockwise
from +x, direction of travel). Capytaine's convention exp(-i w t) holds throughout:

    eta(t) = r(t) * Re( sum_k a_k exp(-i w_k t) )
    F(t)   = r(t) * Re( sum_k a_k X(w_k, beta) exp(-i w_k t) )

with X the excitation per unit amplitude (Froude-Krylov + diffraction) of the hydro database,
interpolated linearly (real and imaginary parts) in frequency and heading, and r(t) the cosine
ramp r = (1 - cos(pi t / T_ramp)) / 2 for t < T_ramp, 1 after.

Kinds: none, regular (H, T), JONSWAP (Hm0 with Tp or Te, gamma, seed, N components), an imported
spectrum (CSV columns f [Hz], S [m^2/Hz]) and an imported elevation time series (CSV columns
t [s], eta [m], decomposed by FFT into its Fourier components, so the series repeats after its
length). Irregular seas use deterministic amplitudes a_k = sqrt(2 S(w_k) dw) with uniformly random
phases and frequencies jittered randomly inside equal bins (no repetition period).
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexsim_common.errors import HexsimInputError, check_finite, check_positive

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

WAVE_KINDS = {0: "none", 1: "regular", 2: "jonswap", 3: "spectrum", 4: "elevation"}


# -- spectra -------------------------------------------------------------------------------------
def jonswap_shape(w: ArrayLike, wp: float, gamma: float) -> Array:
    """Unnormalised JONSWAP shape S(w) (Pierson-Moskowitz times the peak enhancement)."""
    w = np.asarray(w, dtype=float)
    out = np.zeros_like(w)
    pos = w > 0
    wn = w[pos] / wp
    sigma = np.where(w[pos] <= wp, 0.07, 0.09)
    pm = wn**-5 * np.exp(-1.25 * wn**-4)
    out[pos] = pm * gamma ** np.exp(-0.5 * ((wn - 1.0) / sigma) ** 2)
    return out


@functools.lru_cache(maxsize=16)
def _shape_moments(gamma: float) -> tuple[float, float]:
    """(m0, m_-1) of the JONSWAP shape with wp = 1 (numerical, on a fine grid; cached)."""
    w = np.linspace(0.05, 20.0, 200_001)
    s = jonswap_shape(w, 1.0, gamma)
    return float(np.trapezoid(s, w)), float(np.trapezoid(s / w, w))


def jonswap_spectrum(w: ArrayLike, hm0: float, tp: float, gamma: float = 3.3) -> Array:
    """JONSWAP S(w) [m^2 s/rad] normalised exactly to m0 = Hm0^2/16 over 0 < w < infinity."""
    wp = 2 * np.pi / tp
    m0_shape, _ = _shape_moments(gamma)
    return hm0**2 / 16.0 * jonswap_shape(w, wp, gamma) / (m0_shape * wp)


def te_over_tp(gamma: float = 3.3) -> float:
    """Energy period over peak period of a JONSWAP sea, Te/Tp = m_-1/m0 of the shape with wp = 1
    (Te = 2 pi m_-1/m0, Tp = 2 pi). gamma = 1 (Pierson-Moskowitz): Gamma(5/4) / (5/4)^(1/4)."""
    m0, m_1 = _shape_moments(gamma)
    return m_1 / m0


def tp_from_te(te: float, gamma: float = 3.3) -> float:
    """Peak period from the energy period of a JONSWAP sea (:func:`te_over_tp`)."""
    return te / te_over_tp(gamma)


# -- the wave field ------------------------------------------------------------------------------
@dataclass
class WaveField:
    """Wave components at the origin: eta(t) = r(t) Re(sum a_k exp(-i w_k t))."""

    omega: Array  # (N,) rad/s
    amplitude: CArray  # (N,) m, complex
    heading: float = 0.0  # rad
    ramp_time: float = 0.0  # s
    kind: str = "none"

    def ramp(self, t: float) -> float:
        if self.ramp_time <= 0.0 or t >= self.ramp_time:
            return 1.0
        if t <= 0.0:
            return 0.0
        return 0.5 * (1.0 - np.cos(np.pi * t / self.ramp_time))

    def elevation(self, t: ArrayLike) -> Array | float:
        """Wave elevation at the origin [m] at time(s) t."""
        t_arr = np.atleast_1d(np.asarray(t, dtype=float))
        if self.omega.size == 0:
            out = np.zeros_like(t_arr)
        else:
            ph = np.exp(-1j * np.outer(t_arr, self.omega))
            r = np.array([self.ramp(x) for x in t_arr])
            out = r * (ph @ self.amplitude).real
        return out if np.ndim(t) else float(out[0])

    @property
    def hm0(self) -> float:
        """Significant wave height 4 sqrt(m0) of the discrete components [m]."""
        return float(4.0 * np.sqrt(0.5 * np.sum(np.abs(self.amplitude) ** 2)))


def none_waves() -> WaveField:
    return WaveField(np.zeros(0), np.zeros(0, complex), 0.0, 0.0, "none")


def regular_waves(
    height: float, period: float, heading: float = 0.0, ramp_time: float = 0.0, phase: float = 0.0
) -> WaveField:
    """Regular wave of height H (crest to trough) and period T: eta = H/2 cos(w t - phase)."""
    h = check_positive("wave_height", height, allow_zero=True)
    t = check_positive("wave_period", period)
    a = np.array([0.5 * h * np.exp(1j * phase)])
    return WaveField(np.array([2 * np.pi / t]), a, float(heading), ramp_time, "regular")


def _components(
    spectrum,
    w_min: float,
    w_max: float,
    n: int,
    seed: int,
    heading: float,
    ramp_time: float,
    kind: str,
) -> WaveField:
    if n < 1:
        raise HexsimInputError("wave_components", f"must be >= 1, got {n}")
    rng = np.random.default_rng(int(seed))
    edges = np.linspace(w_min, w_max, n + 1)
    dw = np.diff(edges)
    w = edges[:-1] + dw * rng.uniform(0.0, 1.0, n)
    phase = rng.uniform(0.0, 2 * np.pi, n)
    s = np.clip(spectrum(w), 0.0, None)
    a = np.sqrt(2.0 * s * dw) * np.exp(1j * phase)
    return WaveField(w, a, float(heading), ramp_time, kind)


def jonswap_waves(
    hm0: float,
    tp: float | None = None,
    te: float | None = None,
    gamma: float = 3.3,
    heading: float = 0.0,
    seed: int = 1,
    n_components: int = 200,
    ramp_time: float = 0.0,
    w_range: tuple[float, float] | None = None,
) -> WaveField:
    """Irregular JONSWAP sea: Hm0 with Tp, or with Te (Tp from the exact JONSWAP ratio).

    Components span ``w_range`` (default 0.5 wp .. 5 wp), which carries > 99 % of the energy;
    amplitudes are scaled so that the components' m0 equals the target Hm0^2/16 exactly.
    """
    hm0 = check_positive("wave_height", hm0, allow_zero=True)
    gamma = check_positive("wave_gamma", gamma)
    if tp is None:
        if te is None:
            raise HexsimInputError("wave_period", "give Tp or Te")
        tp = tp_from_te(check_positive("wave_period", te), gamma)
    tp = check_positive("wave_period", tp)
    wp = 2 * np.pi / tp
    lo, hi = w_range if w_range is not None else (0.5 * wp, 5.0 * wp)
    wf = _components(
        lambda w: jonswap_spectrum(w, hm0, tp, gamma),
        lo,
        hi,
        int(n_components),
        seed,
        heading,
        ramp_time,
        "jonswap",
    )
    if wf.hm0 > 0:
        wf.amplitude *= hm0 / wf.hm0
    return wf


def read_csv_columns(path: str | Path, field: str) -> tuple[Array, Array]:
    """Two numeric columns of a CSV file (header lines starting with a letter or # skipped)."""
    p = Path(path)
    if not p.is_file():
        raise HexsimInputError(field, f"file not found: {p}")
    try:
        data = np.genfromtxt(p, delimiter=",", comments="#", invalid_raise=True)
        data = data[~np.isnan(data).any(axis=1)] if data.ndim == 2 else data
    except Exception as exc:  # noqa: BLE001 - any parse error is bad input
        raise HexsimInputError(field, f"cannot read {p} as two-column CSV: {exc}") from None
    if data.ndim != 2 or data.shape[1] < 2 or data.shape[0] < 2:
        raise HexsimInputError(field, f"{p}: need at least two rows of two numeric columns")
    return data[:, 0].astype(float), data[:, 1].astype(float)


def spectrum_waves(
    path: str | Path,
    heading: float = 0.0,
    seed: int = 1,
    n_components: int = 200,
    ramp_time: float = 0.0,
) -> WaveField:
    """Irregular sea from an imported spectrum: CSV columns f [Hz], S(f) [m^2/Hz]."""
    f, s = read_csv_columns(path, "wave_file")
    if np.any(np.diff(f) <= 0) or f[0] < 0 or np.any(s < 0):
        raise HexsimInputError("wave_file", "frequencies must increase from >= 0, S must be >= 0")
    w_tab, s_w = 2 * np.pi * f, s / (2 * np.pi)
    lo = max(w_tab[0], 1e-3)
    return _components(
        lambda w: np.interp(w, w_tab, s_w, left=0.0, right=0.0),
        lo,
        w_tab[-1],
        int(n_components),
        seed,
        heading,
        ramp_time,
        "spectrum",
    )


def elevation_waves(
    path: str | Path, heading: float = 0.0, ramp_time: float = 0.0, w_max: float | None = None
) -> WaveField:
    """Waves reproducing an imported elevation series (CSV t [s], eta [m]) at the origin.

    The series is resampled to uniform spacing, its mean removed, and decomposed by FFT; it
    repeats with its own length. Components above ``w_max`` (e.g. the database's range) dropped.
    """
    t, eta = read_csv_columns(path, "wave_file")
    if np.any(np.diff(t) <= 0):
        raise HexsimInputError("wave_file", "times must increase strictly")
    n = len(t)
    dt = (t[-1] - t[0]) / (n - 1)
    tu = t[0] + dt * np.arange(n)
    e = np.interp(tu, t, eta)
    e = e - e.mean()
    c = np.fft.rfft(e) / n
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    a = 2.0 * np.conj(c)  # e = Re(sum 2 conj(c_k) exp(-i w_k (t - t0))) for 0 < k < n/2
    if n % 2 == 0:
        a[-1] *= 0.5
    a = a * np.exp(1j * w * t[0])  # exp(-i w (t - t0)) = exp(-i w t) exp(i w t0)
    keep = w > 0
    if w_max is not None:
        keep &= w <= w_max
    return WaveField(w[keep], a[keep], float(heading), ramp_time, "elevation")


def make_waves(
    kind: int | str,
    height: float = 0.0,
    period: float = 0.0,
    heading: float = 0.0,
    gamma: float = 3.3,
    seed: int = 1,
    ramp_time: float = 0.0,
    n_components: int = 200,
    period_is_te: bool = False,
    wave_file: str = "",
    w_range: tuple[float, float] | None = None,
) -> WaveField:
    """The wave field of an FMU/scenario parameter set (kind 0..4 or its name)."""
    name = WAVE_KINDS.get(kind, kind) if isinstance(kind, int) else str(kind)
    if name not in WAVE_KINDS.values():
        raise HexsimInputError("wave_kind", f"must be one of {WAVE_KINDS}, got {kind!r}")
    heading = check_finite("wave_heading", heading)
    ramp_time = check_positive("ramp_time", ramp_time, allow_zero=True)
    if name == "none":
        return none_waves()
    if name == "regular":
        return regular_waves(height, period, heading, ramp_time)
    if name == "jonswap":
        per = {"te": period} if period_is_te else {"tp": period}
        return jonswap_waves(
            height,
            gamma=gamma,
            heading=heading,
            seed=seed,
            n_components=n_components,
            ramp_time=ramp_time,
            w_range=w_range,
            **per,
        )
    if not wave_file:
        raise HexsimInputError("wave_file", f"wave kind {name!r} needs a file")
    if name == "spectrum":
        return spectrum_waves(wave_file, heading, seed, n_components, ramp_time)
    return elevation_waves(
        wave_file, heading, ramp_time, w_max=None if w_range is None else w_range[1]
    )


# -- excitation ---------------------------------------------------------------------------------
def interpolate_excitation(
    omega_db: Array, headings_db: Array, excitation: CArray, w: ArrayLike, heading: float
) -> CArray:
    """Excitation per unit amplitude at frequencies w and one heading: (len(w), ndof).

    Linear in frequency (clamped to the lowest database frequency below its range, zero above
    it) and in heading (periodic if the database headings close the circle, else the heading
    must lie within their range).
    """
    w = np.atleast_1d(np.asarray(w, dtype=float))
    hd = np.asarray(headings_db, dtype=float)
    if hd.size == 1:
        xb = excitation[:, 0, :]
    else:
        order = np.argsort(hd)
        hd, exc = hd[order], excitation[:, order, :]
        span = hd[-1] - hd[0]
        gap = 2 * np.pi - span
        b = float(heading)
        if gap <= np.max(np.diff(hd)) + 1e-9:  # the headings close the circle: periodic
            b = hd[0] + (b - hd[0]) % (2 * np.pi)
            hd = np.r_[hd, hd[0] + 2 * np.pi]
            exc = np.concatenate([exc, exc[:, :1, :]], axis=1)
        elif not hd[0] - 1e-9 <= b <= hd[-1] + 1e-9:
            # try the heading shifted by whole turns
            b2 = hd[0] + (b - hd[0]) % (2 * np.pi)
            if b2 > hd[-1] + 1e-9:
                raise HexsimInputError(
                    "wave_heading",
                    f"{np.degrees(heading):.1f} deg is outside the database headings "
                    f"{np.degrees(hd[0]):.1f}..{np.degrees(hd[-1]):.1f} deg",
                )
            b = b2
        j = int(np.clip(np.searchsorted(hd, b) - 1, 0, len(hd) - 2))
        f = float(np.clip((b - hd[j]) / (hd[j + 1] - hd[j]), 0.0, 1.0))
        xb = (1 - f) * exc[:, j, :] + f * exc[:, j + 1, :]
    out = np.empty((w.size, xb.shape[1]), dtype=complex)
    for k in range(xb.shape[1]):
        out[:, k] = np.interp(w, omega_db, xb[:, k].real, left=xb[0, k].real, right=0.0) + (
            1j * np.interp(w, omega_db, xb[:, k].imag, left=xb[0, k].imag, right=0.0)
        )
    return out


def content_serial(*arrays: np.ndarray) -> str:
    """A digest of arrays' bytes: equal for equal content, in any process (tells a saved
    state's series or basis from another's, and accepts it in a fresh process)."""
    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


class ExcitationSeries:
    """Fast evaluation of eta(t) and F(t) at a fixed step by rotating phasors (no exp per step).

    ``coeff`` (ndof, N) = X(w_k, beta) * a_k so that F(t) = r(t) Re(coeff @ exp(-i w t)).
    :meth:`at` evaluates the phasors exp(-i w t) exactly; :meth:`at_next` steps them from the
    previous call's time by one rotation exp(-i w h), and re-evaluates them exactly every
    ``RESYNC`` steps (so the phase carries at most RESYNC rotations' round-off, ~1e-15).
    ``extra_rows`` (k, N): more rows multiplied with the phasors in the same product (one
    complex matrix-vector product per step for both, e.g. the Morison drag's wave velocities),
    their products at the phasors' time by :meth:`extra_at`.
    """

    RESYNC = 32

    def __init__(self, waves: WaveField, coeff: CArray, extra_rows: CArray | None = None):
        self.waves = waves
        self.omega = np.asarray(waves.omega, dtype=float)
        self.coeff = np.ascontiguousarray(coeff)  # (ndof, N)
        self.amp = np.ascontiguousarray(waves.amplitude)
        self.ndof = coeff.shape[0]
        self.empty = self.omega.size == 0
        # rows: the ndof force coefficients, then the elevation's amplitudes
        self._rows = np.ascontiguousarray(np.vstack([self.coeff, self.amp[None, :]]))
        self._miw = -1j * self.omega
        self._phasor: tuple[float, NDArray[np.complex128], int] | None = None  # (t, z, age)
        self.serial = content_serial(self.omega, self._rows)  # tells a saved state's series
        self._rot: tuple[float, NDArray[np.complex128]] | None = None  # (h, exp(-i w h))
        # more rows (e.g. the Morison drag's wave velocities) taken in the same product: after
        # the force and elevation rows, their products kept with the phasors' time
        self._all = self._rows
        self._extra: tuple[float, NDArray[np.complex128]] | None = None
        self._n_extra = 0 if extra_rows is None else len(extra_rows)
        if self._n_extra and not self.empty:
            self._all = np.ascontiguousarray(np.vstack([self._rows, extra_rows]))

    def _values(self, t: float, z: NDArray[np.complex128]) -> tuple[Array, float]:
        if self._n_extra:
            p = self._all @ z
            self._extra = (t, p[self.ndof + 1 :])
            y = p.real
        else:
            y = (self._rows @ z).real
        r = self.waves.ramp(t)
        if r == 1.0:  # after the ramp (the same values)
            return y[: self.ndof], float(y[self.ndof])
        return r * y[: self.ndof], r * float(y[self.ndof])

    def at(self, t: float) -> tuple[Array, float]:
        """(F(t), eta(t)) exactly."""
        if self.empty:
            return np.zeros(self.ndof), 0.0
        z = np.exp(self._miw * t)
        self._phasor = (t, z, 0)
        return self._values(t, z)

    def phasor_at(self, t: float) -> NDArray[np.complex128] | None:
        """exp(-i w t) of the last :meth:`at` / :meth:`at_next` if that was at t, else None."""
        ph = self._phasor
        return ph[1] if ph is not None and ph[0] == t else None

    def extra_at(self, t: float) -> NDArray[np.complex128] | None:
        """The extra rows' products with exp(-i w t) (see ``extra_rows``) if the last
        :meth:`at` / :meth:`at_next` was at t (computed now, in the same product as then, if
        it was not kept), else None."""
        ex = self._extra
        if ex is not None and ex[0] == t:
            return ex[1]
        ph = self._phasor
        if not self._n_extra or ph is None or ph[0] != t:
            return None
        self._extra = (t, (self._all @ ph[1])[self.ndof + 1 :])
        return self._extra[1]

    def get_state(self) -> tuple:
        """(serial, phasors :meth:`at_next` would rotate, with their time and age)."""
        return (self.serial, self._phasor)

    def set_state(self, state: tuple) -> bool:
        """Restore :meth:`get_state` of this series (False and nothing done for another's)."""
        if state[0] != self.serial:
            return False
        self._phasor, self._extra = state[1], None
        return True

    def at_next(self, t: float, h: float) -> tuple[Array, float]:
        """(F, eta) at t + h: the phasors of the previous call rotated by exp(-i w h) if that
        call was at t (else, or every RESYNC steps, exactly as :meth:`at`)."""
        ph = self._phasor
        if self.empty or ph is None or ph[0] != t or ph[2] >= self.RESYNC:
            return self.at(t + h)
        rot = self._rot
        if rot is None or rot[0] != h:
            rot = self._rot = (h, np.exp(self._miw * h))
        z = ph[1] * rot[1]
        tn = t + h
        self._phasor = (tn, z, ph[2] + 1)
        return self._values(tn, z)

    def on_grid(self, t0: float, h: float, n: int) -> tuple[Array, Array]:
        """F and eta at t0 + k h, k = 0..n (arrays (n+1, ndof), (n+1,))."""
        if self.empty:
            return np.zeros((n + 1, self.ndof)), np.zeros(n + 1)
        tk = t0 + h * np.arange(n + 1)
        z = np.exp(-1j * np.outer(self.omega, tk))  # (N, n+1)
        r = np.array([self.waves.ramp(x) for x in tk])
        return (r[:, None] * (self.coeff @ z).real.T), r * (self.amp @ z).real


def excitation_coefficients(
    waves: WaveField, omega_db: Array, headings_db: Array, excitation: CArray
) -> CArray:
    """(ndof, N) complex coefficients X(w_k, beta) a_k of the excitation force components."""
    if waves.omega.size == 0:
        return np.zeros((excitation.shape[2], 0), dtype=complex)
    x = interpolate_excitation(omega_db, headings_db, excitation, waves.omega, waves.heading)
    return (x * waves.amplitude[:, None]).T
