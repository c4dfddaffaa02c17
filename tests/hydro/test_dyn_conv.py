"""Radiation memory by direct convolution (``radiation`` option 1).

The discrete convolution is checked on an analytic kernel K(t) = exp(-a t) cos(b t), whose
transfer function K^(w) = int_0^inf K(t) exp(i w t) dt = B(w) - i w (A(w) - A_inf) is
(1/2) [1 / (a - i (w + b)) + 1 / (a - i (w - b))]; the kernel matched to a database must give
back its B(w) and A(w) - A_inf at the database frequencies; the time-domain model with it must
match the frequency-domain solution in regular waves (the baseline's runs are slow).
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro_fmu.timedomain.dynamics import HydroDynamics, Options
from hydro_fmu.timedomain.pto import PTOSettings, optimal_damping
from hydro_fmu.timedomain.radiation import (
    Convolution,
    RadiationModel,
    discrete_transfer,
    matched_kernel,
    rebuild_coefficients,
    zoh_factor,
)
from hydro_fmu.timedomain.reduction import frequency_response
from hydro_fmu.timedomain.waves import regular_waves
from tests.hydro.test_dyn_checks import (
    _baseline,
    _small,
    _steady,
    _steady_with_modes,
    mooring_stiffness,
    periods,
    slow_modes,
)

A_K, B_K = 0.3, 1.1  # 1/s, rad/s


def _analytic(w):
    return 0.5 * (1 / (A_K - 1j * (w + B_K)) + 1 / (A_K - 1j * (w - B_K)))


def _stepped_force(conv: Convolution, w: float, dt: float, n: int) -> complex:
    """Steady complex amplitude of the memory force for u = cos(w t) (one scalar DOF)."""
    f = np.empty(n)
    t = dt * np.arange(n)
    for k in range(n):
        conv.push(np.array([np.cos(w * t[k])]))
        f[k] = conv.force()[0]
    sel = t > t[-1] - 40.0
    return _steady(t[sel], f[sel], w)


@pytest.mark.parametrize("w", [0.4, 1.1, 2.5])
def test_convolution_of_analytic_kernel_gives_its_b_and_a(w):
    dt = 0.02
    t = np.arange(0.0, 60.0 + 1e-9, 0.05)  # tabulated coarser than the step (interpolated)
    k = (np.exp(-A_K * t) * np.cos(B_K * t))[:, None, None]
    conv = Convolution(t, k, dt)
    f = _stepped_force(conv, w, dt, int(120 / dt))
    ref = _analytic(w)
    # u = Re(e^{-i w t}) -> F = Re(K^ e^{-i w t}): B = Re K^, w (A - A_inf) = -Im K^
    assert abs(f - ref) < 2e-3 * abs(ref), (f, ref)
    # the discrete transfer function (what the matching uses) is what the stepping gives
    g = conv.kernel
    h = discrete_transfer(g, dt, np.array([w]))[0, 0, 0] / zoh_factor(np.array([w]), dt)[0]
    assert abs(h - f) < 1e-6 * abs(ref)
    # the diagnostic rebuilds B and A - A_inf of the kernel
    b, a = rebuild_coefficients(t, k[:, 0, 0], np.array([w]))
    assert b[0] == pytest.approx(ref.real, abs=2e-3 * abs(ref))
    assert a[0] == pytest.approx(-ref.imag / w, abs=2e-3 * abs(ref) / w)


def test_matched_kernel_reproduces_b_and_a_at_database_frequencies():
    model = _small()[0]
    dt = 0.02
    taps, g = matched_kernel(model.omega, model.damping, model.added_mass, model.added_mass_inf, dt)
    assert taps[0] == 0 and taps[1] == 1
    h = discrete_transfer(g, dt, model.omega, taps)
    ref = model.damping - 1j * model.omega[:, None, None] * (
        model.added_mass - model.added_mass_inf
    )
    scale = np.abs(ref).max(axis=0) + 1e-30
    assert np.max(np.abs(h - ref) / scale) < 1e-4  # of each pair's peak
    assert np.abs(g.sum(axis=0)).max() < 1e-6 * np.abs(ref).max()  # no force at constant u


def _regular_wave_errors(model, period, heading_deg, rad, f_moor):
    """(worst DOF error, worst power error) of the convolution model against the frequency-domain
    solution, as in test_dyn_checks (same scales and tolerances)."""
    w = 2 * np.pi / period
    beta = np.radians(heading_deg)
    a, b = model.interp(w)
    bp = optimal_damping(w, model.mass[6, 6], a[6, 6], b[6, 6], model.stiffness[6, 6])
    pto = PTOSettings(damping=np.full(3, bp))
    kext = mooring_stiffness(model)
    dyn = HydroDynamics(
        model,
        regular_waves(1.0, period, beta, ramp_time=3 * period),
        pto,
        Options(external_stiffness=kext, radiation="conv"),
        radiation_model=rad,
    )
    t_end = 3 * period + max(300.0, 100 * period)
    rec = dyn.run(t_end, 0.02, f_ext=[0, 0, -f_moor, 0, 0, 0])
    x_fd = 0.5 * frequency_response(model, w, beta, pto, kext)
    # steady amplitudes from the record after the ramp with the slow free modes fitted alongside
    # (as test_dyn_checks); their eigenvalues those of the same model with the state-space
    # memory the kernel was matched from (close to the convolution's: 15.3 s decays in 290 s
    # with it, 240 s in the frequency domain)
    lam = np.zeros(0, dtype=complex)
    if rad.prior is not None:
        ss = RadiationModel(*rad.prior, np.zeros((0, 9, 9)), np.zeros(0))
        opt = Options(external_stiffness=kext)
        lam = slow_modes(HydroDynamics(model, pto=pto, options=opt, radiation_model=ss))
    after = rec["t"] > 3 * period + 50.0
    t = rec["t"][after]
    x_td = np.array([_steady_with_modes(t, rec["q"][after, k], w, lam) for k in range(9)])
    trans, rot = np.abs(x_fd[:3]).max(), np.abs(x_fd[3:]).max()
    err = [
        abs(x_td[k] - x_fd[k]) / (abs(x_fd[k]) + (2e-3 / 0.03) * (trans if k < 3 else rot))
        for k in range(9)
    ]
    p_fd = 0.5 * bp * w**2 * np.abs(x_fd[6:9]) ** 2
    np.testing.assert_allclose(
        rec["pto_power"], bp * rec["u"][:, 6:9] ** 2, rtol=1e-9, atol=1e-9 * p_fd.max()
    )
    u_td = np.array([_steady_with_modes(t, rec["u"][after, k], w, lam) for k in (6, 7, 8)])
    p_td = 0.5 * bp * np.abs(u_td) ** 2  # the mean of damping x rate^2 in the steady state
    perr = [abs(p_td[i] - p_fd[i]) / (p_fd[i] + 1e-3 * p_fd.max()) for i in range(3)]
    return max(err), max(perr)


def test_regular_waves_convolution_small_system():
    model = _small()[0]
    rad = HydroDynamics(model, options=Options(radiation="conv")).rad
    assert rad.n_states == 0 and rad.has_convolution
    f_moor = float(model.static_force[2])
    period = periods(model)[2]
    e, ep = _regular_wave_errors(model, period, 60.0, rad, f_moor)
    print(f"small T={period:.1f}s 60 deg: DOF {e:.4f} power {ep:.4f}")
    assert e < 0.03 and ep < 0.05


def test_regular_waves_convolution_baseline_longest_period():
    """The hardest of the baseline's cases (flaps near their hinge resonance) in the default
    suite; all five periods and both headings in the slow test below."""
    model, rad = _baseline_conv()
    period = periods(model)[-1]
    e, ep = _regular_wave_errors(model, period, 60.0, rad, float(model.static_force[2]))
    print(f"baseline T={period:.1f}s 60 deg: DOF {e:.4f} power {ep:.4f}")
    assert e < 0.03 and ep < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("heading_deg", [0.0, 60.0])
def test_regular_waves_convolution_baseline(heading_deg):
    model, rad = _baseline_conv()
    f_moor = float(model.static_force[2])
    out = []
    for period in periods(model):
        e, ep = _regular_wave_errors(model, period, heading_deg, rad, f_moor)
        out.append((period, e, ep))
    print("baseline", heading_deg, [f"T={p:.1f}s {e:.4f} {ep:.4f}" for p, e, ep in out])
    assert all(e < 0.03 and ep < 0.05 for _, e, ep in out), out


def test_baseline_diagnostic_tabulated_kernel_vs_matched():
    """Why the database's K(t) cannot serve the convolution, rebuilt at the five test
    frequencies: cut at 60 s (its sharp flap resonances still ring) it gives the flap damping at
    0.43 rad/s with the wrong sign; even from B on a fine grid over 800 s, Kramers-Kronig with B
    truncated at 3 rad/s misses the BEM flap A - A_inf by > 1 % (~10 x that on the motion near
    the flap resonance). The matched kernel gives both exactly at the step actually used."""
    from hydro_fmu.timedomain.radiation import irf_from_damping

    model = _baseline()[0]
    w_all = model.omega
    idx = [int(np.argmin(np.abs(w_all - 2 * np.pi / p))) for p in periods(model)]
    w = w_all[idx]
    f = 6  # flap 1
    b_ref = model.damping[idx, f, f]
    a_ref = model.added_mass[idx, f, f] - model.added_mass_inf[f, f]
    b_tab, _ = rebuild_coefficients(model.irf_time, model.irf[:, f, f], w)
    k_low = int(np.argmin(w))
    assert b_tab[k_low] < -2 * b_ref[k_low]  # about -5 x the BEM value
    wf = np.arange(0.001, w_all[-1] + 1e-9, 0.001)
    t = np.arange(0.0, 800.0, 0.02)
    k = irf_from_damping(wf, np.interp(wf, w_all, model.damping[:, f, f]), t)
    b_kk, a_kk = rebuild_coefficients(t, k, w)
    assert np.max(np.abs(b_kk / b_ref - 1)) < 0.03  # B is recovered with a long, fine K
    a_err = np.abs(a_kk - a_ref) / np.abs(model.added_mass[idx, f, f])
    print("flap A from B alone, error of |A| at", np.round(w, 3), np.round(a_err, 4))
    assert a_err.max() > 0.01  # but A is not: the data are not KK-consistent
    taps, g = matched_kernel(w_all, model.damping, model.added_mass, model.added_mass_inf, 0.02)
    h = discrete_transfer(g[:, f : f + 1, f : f + 1], 0.02, w, taps)[:, 0, 0]
    np.testing.assert_allclose(h.real, b_ref, rtol=1e-6, atol=1e-9 * np.abs(b_ref).max())
    np.testing.assert_allclose(-h.imag / w, a_ref, rtol=1e-6)


_BASELINE_CONV: dict = {}


def _baseline_conv():
    """The baseline model and its convolution radiation as the dynamics makes it (cached)."""
    if not _BASELINE_CONV:
        model = _baseline()[0]
        rad = HydroDynamics(model, options=Options(radiation="conv")).rad
        _BASELINE_CONV.update(model=model, rad=rad)
    return _BASELINE_CONV["model"], _BASELINE_CONV["rad"]


@pytest.mark.independent
@pytest.mark.parametrize("dt", [0.02, 0.1])
def test_convolution_damping_passive_between_database_frequencies(dt):
    """A radiation damping matrix is positive semi-definite at every frequency (the body cannot
    draw energy from still water). The convolution's stepped Re K^(w) (zero-order hold included:
    the force that acts) on a 0.0025 rad/s grid, against the collective flap motion (the three
    flaps in phase) in 0.3-0.6 rad/s, where the flaps' hinge modes lie and the BEM damping rises
    from 0.13 to 7.7 MN m s: it must not fall below -0.2 MN m s (5 % of the PTO damping there,
    ~4 MN m s). From K(t) of B alone the matched kernel gave -28 MN m s at 0.395 rad/s, which
    made the 3 cm walls' collective flap mode (15.3 s, 1 % damped) grow."""
    model, rad = _baseline_conv()
    conv = rad.convolution(dt)
    w = np.arange(0.3, 0.6, 0.0025)
    h = discrete_transfer(conv.kernel, dt, w, conv.taps)
    v = np.r_[np.zeros(6), np.ones(3) / np.sqrt(3)]
    coll = np.einsum("i,wij,j->w", v, h.real, v)
    print(f"dt={dt}: collective flap damping min {coll.min() / 1e6:.3f} MN m s", w[coll.argmin()])
    assert coll.min() > -0.2e6, (coll.min(), w[np.argmin(coll)])


@pytest.mark.regression
def test_cached_state_space_fit_gives_the_fitted_convolution():
    """radiation = 1 in the FMU takes the shipped state-space fit as the convolution's prior
    (no refit at start-up): the same kernel as fitting the convolution afresh."""
    from hydro_fmu.io.bemio import BASELINE_FILE
    from hydro_fmu.timedomain.assemble import file_key
    from hydro_fmu.timedomain.radiation import RadiationModel
    from tests.hydro.baseline_fit import baseline_radiation_cache

    model, fitted = _baseline_conv()
    ss = RadiationModel.load(baseline_radiation_cache(), file_key(BASELINE_FILE))
    data = (model.omega, model.damping, model.added_mass, model.added_mass_inf)
    cached = ss.convolved(model.irf_time, model.irf, data)
    assert cached is not None and cached.n_states == 0
    for dt in (0.02, 0.05):
        a, b = cached.convolution(dt), fitted.convolution(dt)
        np.testing.assert_allclose(a.kernel, b.kernel, rtol=0, atol=1e-12 * np.abs(b.kernel).max())
