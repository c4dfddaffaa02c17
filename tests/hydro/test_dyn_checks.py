"""The issue's checks of the time-domain model, on the small capytaine-solved hinged-flap system
and on the shipped baseline database (skipped if it is not there).

References are independent of the time stepping: the frequency-domain solution of the same
database [-w^2 (M + A(w)) - i w (B(w) + B_pto) + C] X = F(w) (capytaine's exp(-i w t)), and the
complex natural frequencies of that same frequency-domain system (A, B at the root's frequency).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from hydro_fmu.timedomain.dynamics import HydroDynamics, Options
from hydro_fmu.timedomain.pto import PTOSettings, optimal_damping
from hydro_fmu.timedomain.radiation import ss_transfer_mimo
from hydro_fmu.timedomain.reduction import ReducedModel, frequency_response
from hydro_fmu.timedomain.waves import regular_waves
from tests.hydro.test_dyn_database import F_MOOR, small_system


def _small():
    from tests.hydro.test_dyn_database import CYL_R, FLAP, HINGES

    db, q0, c = small_system()
    model = ReducedModel.from_database(db, c, q0)
    width = 2 * max(CYL_R, np.max(np.abs(HINGES[:, 1]) + FLAP[0] / 2))
    return model, width


def _baseline():
    import tomllib

    from hydro_fmu.design.platform import design_from_dict
    from hydro_fmu.io.bemio import BASELINE_FILE, read_database

    if not BASELINE_FILE.is_file():
        pytest.skip("baseline hydro database not shipped")
    db = read_database(BASELINE_FILE)
    design = design_from_dict(tomllib.loads(db.design_toml))
    return ReducedModel.from_database(db), 2 * design.l_s  # width across heading 0


_CACHE: dict = {}


@pytest.fixture(scope="module", params=["small", "baseline"])
def system(request):
    if request.param not in _CACHE:
        model, width = _small() if request.param == "small" else _baseline()
        _CACHE[request.param] = SimpleNamespace(
            name=request.param,
            model=model,
            dyn=HydroDynamics(model),
            width=width,
            f_moor=float(model.static_force[2]),
        )
    return _CACHE[request.param]


@pytest.fixture(scope="module")
def model():
    return _small()[0]


def test_radiation_fit_is_passive_and_close(system):
    model, dyn = system.model, system.dyn
    rad = dyn.rad
    assert rad.passive and rad.n_states > 0
    diag = [f for f in rad.fits if f.i == f.j and f.method == "ss"]
    assert len(diag) >= 6
    for f in rad.fits:
        if f.method == "ss":
            assert f.r2_b > 0.95 and f.r2_a > 0.95, f
    # Re K^(w) (symmetric part) positive semi-definite over and beyond the database's range
    w = np.geomspace(0.01, 1.2 * model.omega[-1], 400)
    kw = ss_transfer_mimo(rad.a, rad.b, rad.c, w)
    d = 1 / np.sqrt(np.diag(model.mass + model.added_mass_inf))
    sym = 0.5 * (kw.real + np.swapaxes(kw.real, 1, 2)) * d[:, None] * d[None, :]
    lam = np.linalg.eigvalsh(sym)
    assert lam[:, 0].min() > -1e-3 * lam[:, -1].max()
    # the coupled linear system is stable
    assert dyn._stable()


def test_still_water_with_mooring_pull_stays_put(system):
    dyn = HydroDynamics(system.model, radiation_model=system.dyn.rad)
    rec = dyn.run(600.0, 0.02, f_ext=[0, 0, -system.f_moor, 0, 0, 0], record_every=50)
    q = rec["q"]
    assert np.abs(q[:, :3]).max() < 1e-3
    assert np.degrees(np.abs(q[:, 3:]).max()) < 0.01


def _fd_roots(model, dof):
    """Complex natural frequencies w (Re w > 0) of the frequency-domain system,
    det(-w^2 (M + A(Re w)) - i w B(Re w) + C) = 0, whose mode moves ``dof`` noticeably.

    For A, B frozen at w_g the roots are the eigenvalues of a linear pencil; a root whose real
    part falls within the bin around w_g is then refined by a damped fixed-point iteration
    (w <- w + 0.25 (root at Re w - w); undamped it cycles where A(w) changes fast, as the 3 cm
    flaps' 10.5 s root does) and kept if it converged.
    """
    m, c = model.mass, model.stiffness
    n = len(m)

    def eig(wg):
        a, b = model.interp(float(np.clip(wg, model.omega[0], model.omega[-1])))
        big = np.block(
            [
                [np.zeros((n, n)), np.eye(n)],
                [-np.linalg.solve(m + a, c), -np.linalg.solve(m + a, b)],
            ]
        )
        s, vec = np.linalg.eig(big)
        return 1j * s, vec[:n]  # w = i s for exp(-i w t) = exp(s t)

    roots = []
    grid = np.arange(0.1, model.omega[-1], 0.02)
    for wg in grid:
        w, vec = eig(wg)
        for k in np.nonzero(np.abs(w.real - wg) <= 0.01)[0]:
            r = w[k]
            for _ in range(100):
                ww, vv = eig(r.real)
                j = np.argmin(np.abs(ww - r))
                r = r + 0.25 * (ww[j] - r)
            ww, vv = eig(r.real)
            j = np.argmin(np.abs(ww - r))
            if abs(ww[j] - r) > 1e-6 * abs(r):
                continue  # not converged
            r, v = ww[j], vv[:, j]
            v = v / np.r_[20.0, 20.0, 20.0, np.ones(n - 3)]  # translations per 20 m lever
            if abs(v[dof]) > 0.2 * np.abs(v).max():
                roots.append(r)
    return np.array(roots)


def _dominant_period(t, x, order=12):
    """Damped period of the strongest mode in a decay record (Kung / ERA on the signal)."""
    from hydro_fmu.timedomain.radiation import era_fit

    dt = t[1] - t[0]
    for order in (12, 10, 14, 8, 16, 6, 18, 4):
        sys_ = era_fit(x, dt, order)
        if sys_ is not None:
            break
    a, b, c = sys_
    lam, vec = np.linalg.eig(a)
    amp = np.abs((c @ vec) * np.linalg.solve(vec, b))
    osc = np.abs(lam.imag) > 1e-3
    k = np.argmax(np.where(osc, amp, -1))
    return 2 * np.pi / abs(lam[k].imag)


@pytest.mark.parametrize(
    "dof,x0,guess", [(2, 0.2, 1.0), (4, np.radians(1.0), 2.0), (6, np.radians(5.0), 1.5)]
)
def test_free_decay_period_matches_linear_eigenvalue(system, dof, x0, guess):
    model = system.model
    dyn = HydroDynamics(model, radiation_model=system.dyn.rad)
    q0 = np.zeros(9)
    q0[dof] = x0
    dyn.reset(q0)
    rec = dyn.run(200.0, 0.02, f_ext=[0, 0, -system.f_moor, 0, 0, 0])
    t = np.r_[0.0, rec["t"]][::10]
    x = np.r_[x0, rec["q"][:, dof]][::10]
    period = _dominant_period(t, x)
    roots = _fd_roots(model, dof)
    ref = 2 * np.pi / roots.real[np.argmin(np.abs(2 * np.pi / roots.real - period))]
    assert abs(period / ref - 1) < 0.03, (period, ref)


def periods(model):
    """Five periods in 4-16 s on the database's frequency grid (no interpolation in the
    reference), nearest 4, 6.3, 7.9, 10.5 and 15.7 s."""
    out = []
    for target in (1.55, 1.0, 0.8, 0.6, 0.4):
        w = model.omega[(model.omega >= 2 * np.pi / 16) & (model.omega <= 2 * np.pi / 4)]
        out.append(2 * np.pi / w[np.argmin(np.abs(w - target))])
    return out


def _steady(t, y, w):
    """Complex amplitude Y with y ~ Re(Y exp(-i w t)) + a + b t (least squares)."""
    g = np.c_[np.cos(w * t), np.sin(w * t), np.ones_like(t), t]
    c = np.linalg.lstsq(g, y, rcond=None)[0]
    return c[0] + 1j * c[1]  # Re((c0 + i c1) e^{-iwt}) = c0 cos + c1 sin


def _steady_with_modes(t, y, w, lam):
    """Complex amplitude Y with y ~ Re(Y exp(-i w t)) + a + b t + the free modes exp(lam t)
    (least squares): the steady state of a linear system whose slow transients have not died
    out, given its eigenvalues ``lam`` (one per conjugate pair)."""
    cols = [np.cos(w * t), np.sin(w * t), np.ones_like(t), t]
    for lm in lam:
        e = np.exp(lm * (t - t[0]))
        cols += [e.real] if abs(lm.imag) < 1e-9 else [e.real, e.imag]
    c = np.linalg.lstsq(np.array(cols).T, y, rcond=None)[0]
    return c[0] + 1j * c[1]


def slow_modes(dyn, decay: float = 50.0):
    """Eigenvalues of the linear model (one per pair) decaying slower than ``decay`` seconds."""
    lam = np.linalg.eigvals(dyn.A)
    return lam[(lam.real > -1.0 / decay) & (lam.imag >= 0)]


def mooring_stiffness(model, period=60.0):
    """A linearised mooring: surge, sway and yaw springs giving ~60 s periods (the hydro model
    alone has no horizontal restoring; free drift makes the comparison ill-conditioned)."""
    k = np.zeros((6, 6))
    for i in (0, 1, 5):
        k[i, i] = (model.mass[i, i] + model.added_mass_inf[i, i]) * (2 * np.pi / period) ** 2
    return k


@pytest.mark.parametrize("heading_deg", [0.0, 60.0])
def test_regular_waves_match_frequency_domain(system, heading_deg):
    model, rad = system.model, system.dyn.rad
    beta = np.radians(heading_deg)
    PERIODS = periods(model)
    errors = []
    bopt = []
    for period in PERIODS:
        w = 2 * np.pi / period
        a, b = model.interp(w)
        k = 6
        bopt.append(optimal_damping(w, model.mass[k, k], a[k, k], b[k, k], model.stiffness[k, k]))
    for period, bp in zip(PERIODS, bopt, strict=True):
        w = 2 * np.pi / period
        pto = PTOSettings(damping=np.full(3, bp))
        kext = mooring_stiffness(model)
        dyn = HydroDynamics(
            model,
            regular_waves(1.0, period, beta, ramp_time=3 * period),
            pto,
            Options(external_stiffness=kext),
            radiation_model=rad,
        )
        t_end = 3 * period + max(300.0, 50 * period)
        rec = dyn.run(t_end, 0.02, f_ext=[0, 0, -system.f_moor, 0, 0, 0])
        x_fd = 0.5 * frequency_response(model, w, beta, pto, kext)  # amplitude H/2 = 0.5 m
        # the steady amplitude from the whole record after the ramp, the slow free modes
        # fitted alongside: at the 3 cm walls the modes at 16.3 s (0.3 % damped, flaps with
        # pitch) and 15.3 s (collective flaps) still ring at the end of the run near 15 s
        after = rec["t"] > 3 * period + 50.0
        t, lam = rec["t"][after], slow_modes(dyn)
        x_td = np.array([_steady_with_modes(t, rec["q"][after, k], w, lam) for k in range(9)])
        trans = np.abs(x_fd[:3]).max()
        rot = np.abs(x_fd[3:]).max()
        p_fd = 0.5 * bp * w**2 * np.abs(x_fd[6:9]) ** 2
        # the PTO's power output is damping x rate^2 at every sample; its steady mean from the
        # steady flap rate (the slow modes' beating does not average out over 6 periods)
        np.testing.assert_allclose(
            rec["pto_power"], bp * rec["u"][:, 6:9] ** 2, rtol=1e-9, atol=1e-9 * p_fd.max()
        )
        u_td = np.array([_steady_with_modes(t, rec["u"][after, k], w, lam) for k in (6, 7, 8)])
        p_td = 0.5 * bp * np.abs(u_td) ** 2
        for k in range(9):
            scale = trans if k < 3 else rot
            err = abs(x_td[k] - x_fd[k]) / (abs(x_fd[k]) + (2e-3 / 0.03) * scale)
            tol = 0.03
            errors.append(
                (
                    err / tol,
                    f"T={period:.1f}s {heading_deg}deg dof {k}: rel err {err:.4f} (tol {tol})",
                )
            )
        for i in range(3):
            err = abs(p_td[i] - p_fd[i]) / (p_fd[i] + 1e-3 * p_fd.max())
            errors.append(
                (err / 0.05, f"T={period:.1f}s {heading_deg}deg power {i + 1}: rel err {err:.4f}")
            )
    # (the flaps work near their hinge resonance in the longest waves, where the motion is most
    # sensitive to the fit of A(w): see radiation.RESIDUE_BANDS)
    worst = sorted(errors, reverse=True)[:5]
    print(system.name, heading_deg, [w[1] for w in worst])
    assert worst[0][0] < 1.0, worst


def test_absorbed_power_below_incident_and_symmetric(system):
    from hexsim_common.constants import RHO_WATER, G

    model = system.model
    for period in [5.0, 8.0, 12.0]:
        w = 2 * np.pi / period
        a, b = model.interp(w)
        bp = optimal_damping(w, model.mass[6, 6], a[6, 6], b[6, 6], model.stiffness[6, 6])
        pto = PTOSettings(damping=np.full(3, bp))
        kext = mooring_stiffness(model)
        dyn = HydroDynamics(
            model,
            regular_waves(1.0, period, 0.0, ramp_time=20.0),
            pto,
            Options(external_stiffness=kext),
            radiation_model=system.dyn.rad,
        )
        t_end = 20.0 + max(300.0, 20 * period)
        rec = dyn.run(t_end, 0.02, f_ext=[0, 0, -system.f_moor, 0, 0, 0])
        p = rec["pto_power"][rec["t"] > t_end - 5 * period].mean(axis=0)
        k = w**2 / G  # deep water
        cg = 0.5 * w / k
        p_inc = 0.125 * RHO_WATER * G * 1.0**2 * cg  # W/m, H = 1 m
        print(system.name, period, p, p.sum() / (p_inc * system.width))
        assert p.sum() <= p_inc * system.width
        assert p.min() > 0
        assert abs(p[1] / p[2] - 1) < 0.02


def test_state_save_restore_and_integrators_agree(model):
    waves = regular_waves(1.0, 7.0, np.radians(30.0), ramp_time=10.0)
    pto = PTOSettings(damping=np.full(3, 1e5))
    dyn = HydroDynamics(model, waves, pto)
    dyn.run(20.0, 0.02)
    st = dyn.get_state()
    a = dyn.run(30.0, 0.02)["q"]
    dyn.set_state(st)
    b = dyn.run(30.0, 0.02)["q"]
    np.testing.assert_array_equal(a, b)
    rk = HydroDynamics(model, waves, pto, Options(integrator="rk4"), radiation_model=dyn.rad)
    c = rk.run(30.0, 0.02)["q"]
    dyn.reset()
    d = dyn.run(30.0, 0.02)["q"]
    np.testing.assert_allclose(c, d, atol=2e-3 * np.abs(d).max())


def test_end_stop_and_angle_mode(model):
    k = model.stiffness[6, 6]
    # prescribed angle: a stiff PI holds 20 deg on flap 1 (against its hydrostatic restoring)
    pto = PTOSettings(
        mode="angle",
        angle_set=np.radians([20.0, 0, 0]),
        kp=np.full(3, 20 * k),
        ki=np.full(3, 10 * k),
        kd=np.full(3, 2 * np.sqrt(20 * k * model.mass[6, 6])),
    )
    dyn = HydroDynamics(model, pto=pto)
    rec = dyn.run(120.0, 0.02, f_ext=[0, 0, -F_MOOR, 0, 0, 0])
    assert np.degrees(rec["q"][-1, 6]) == pytest.approx(20.0, abs=0.05)
    # end stops: a large torque pushes flap 1 against its 60 deg stop, which holds it near 60
    pto = PTOSettings(stop_stiffness=np.full(3, 500 * k), stop_damping=np.full(3, 0.0))
    dyn = HydroDynamics(model, pto=pto)
    f = np.zeros(6)
    q0, u0 = np.r_[np.zeros(6), np.radians(58.0), 0, 0], np.r_[np.zeros(6), 1.0, 0, 0]
    dyn.reset(q0=q0, u0=u0)
    rec = dyn.run(10.0, 0.02, f_ext=f + [0, 0, -F_MOOR, 0, 0, 0])
    free = HydroDynamics(model, radiation_model=dyn.rad)
    free.reset(q0=q0, u0=u0)
    rec_free = free.run(10.0, 0.02, f_ext=f + [0, 0, -F_MOOR, 0, 0, 0])
    assert np.degrees(rec_free["q"][:, 6].max()) > 65.0  # without the stop it swings beyond
    assert np.degrees(rec["q"][:, 6].max()) < 60.0 + 4.0


def test_substeps_never_longer_than_internal_step(model):
    """dt / internal_step = 2.5 (0.05 s / 0.02 s), a few ulp either way as fmpy's steps are:
    always 3 sub-steps of dt / 3, one warning; the run matches one at a 0.01-s step."""
    import logging

    from hydro_fmu.timedomain.dynamics import log as dyn_log

    waves = regular_waves(1.0, 7.0, np.radians(30.0), ramp_time=10.0)
    pto = PTOSettings(damping=np.full(3, 1e5))
    dyn = HydroDynamics(model, waves, pto, Options(dt=0.02))
    ref = HydroDynamics(model, waves, pto, Options(dt=0.01), radiation_model=dyn.rad)
    assert dyn._substeps(0.04) == (2, 0.02)
    assert dyn._substeps(0.02 * (1 + 4e-16))[0] == 1
    records: list[logging.LogRecord] = []
    handler = logging.Handler()
    handler.emit = records.append
    dyn_log.addHandler(handler)
    try:
        for dt in (0.05 * (1 - 2e-16), 0.05, 0.05 * (1 + 2e-16)):
            n, h = dyn._substeps(dt)
            assert n == 3 and h <= 0.02
        t = 0.0
        for k in range(400):
            dt = 0.05 * (1 + (-1) ** k * 2e-16)
            dyn.step(t, dt, np.zeros(6))
            ref.step(t, dt, np.zeros(6))
            t += dt
    finally:
        dyn_log.removeHandler(handler)
    warnings = [r for r in records if r.levelno == logging.WARNING and "sub-steps" in r.msg]
    assert len(warnings) == 1
    # first-order hold of the excitation: O((w h)^2 / 12) ~ 2e-5 apart at h = 1/60 s vs 0.01 s
    np.testing.assert_allclose(dyn.X[:9], ref.X[:9], rtol=0, atol=2e-4 * np.abs(ref.X[:9]).max())


def test_modal_step_matches_dense_step(system):
    """The exact step in modal coordinates (default) against the dense [Phi | G0 | G1] product:
    the same trajectory to round-off, through the end-stop fallback, save/restore bit-exact."""
    model, rad = system.model, system.dyn.rad
    waves = regular_waves(1.0, 7.0, np.radians(30.0), ramp_time=10.0)
    k = model.stiffness[6, 6]
    pto = PTOSettings(
        damping=np.full(3, 1e5), stop_stiffness=np.full(3, 500 * k), stop_damping=np.zeros(3)
    )
    runs = []
    for modal in (True, False):
        dyn = HydroDynamics(model, waves, pto, Options(modal=modal), radiation_model=rad)
        assert (dyn._step_setup(0.02)[3] is not None) == modal
        # flap 1 thrown against its stop at first (RK4 steps), then free in waves
        dyn.reset(q0=np.r_[np.zeros(6), np.radians(58.0), 0, 0], u0=np.r_[np.zeros(6), 1, 0, 0])
        f = [1e4, 0, -system.f_moor, 0, 0, 0]
        rec = dyn.run(30.0, 0.02, f_ext=f)
        st = dyn.get_state()
        a = dyn.run(40.0, 0.02, f_ext=f)
        dyn.set_state(st)
        b = dyn.run(40.0, 0.02, f_ext=f)
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
        runs.append({key: np.r_[rec[key], a[key]] for key in a})
    assert np.degrees(runs[1]["q"][:, 6].max()) > 59.0  # the stop was reached
    for key in ("q", "u", "acc", "pto_torque", "pto_power"):
        x, y = runs[0][key], runs[1][key]
        scale = np.abs(y).max(axis=0)
        # a DOF that does not move (baseline yaw at 30 deg: 4e-12 rad) is held to round-off of
        # the largest one (1e-12 of it)
        floor = 1e-12 * scale.max() + 1e-300
        np.testing.assert_array_less(np.abs(x - y).max(axis=0), 1e-9 * scale + floor)
