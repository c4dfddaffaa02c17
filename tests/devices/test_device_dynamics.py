"""Device time-domain model against the device's own frequency-domain solution (independent
code: a linear solve per frequency) in regular waves, and free decays against eigen-analysis."""

import numpy as np
import pytest

from hydro_fmu.device.dynamics import DeviceDynamics
from hydro_fmu.device.model import build_device_model
from hydro_fmu.timedomain.waves import regular_waves

DT, H, RAMP, END = 0.1, 2.5, 100.0, 400.0  # WEC-Sim's step, wave height and ramp


@pytest.fixture(scope="module")
def rm3():
    model = build_device_model("rm3")
    return model, DeviceDynamics(model, internal_step=DT).rad


@pytest.fixture(scope="module")
def oswec():
    model = build_device_model("oswec")
    return model, DeviceDynamics(model, internal_step=DT).rad


def run(model, rad, period=None, x0=None, end=END):
    """(t, q (n+1, n_q), absorbed PTO power (n+1, n_pto)) from rest or from x0."""
    waves = regular_waves(H, period, 0.0, RAMP) if period else None
    dyn = DeviceDynamics(model, waves, internal_step=DT, radiation=rad)
    if x0 is not None:
        dyn.X[: model.n_q] = x0
    n = int(round(end / DT))
    q = np.zeros((n + 1, model.n_q))
    p = np.zeros((n + 1, len(dyn.ptos)))
    q[0] = dyn.q
    for k in range(n):
        dyn.step(k * DT, DT)
        q[k + 1], p[k + 1] = dyn.q, dyn.pto_power()
    return DT * np.arange(n + 1), q, p


def steady_amplitude(t, y, period, cycles):
    """Complex amplitude Y of y = Re(Y exp(-i w t)) over the last whole ``cycles``."""
    w = 2 * np.pi / period
    sel = t >= t[-1] - cycles * period - 1e-9
    tt, yy = t[sel], y[sel]
    return 2 * np.trapezoid(yy * np.exp(1j * w * tt)[:, None], tt, axis=0) / (tt[-1] - tt[0])


def crossing_period(t, y):
    z = np.where((y[:-1] > 0) & (y[1:] <= 0))[0]
    tz = t[z] + (t[1] - t[0]) * y[z] / (y[z] - y[z + 1])
    return float(np.mean(np.diff(tz)[1:4]))


def _check(name, td, fd, rows):
    ratio, dphase = abs(td) / abs(fd), np.degrees(np.angle(td / fd))
    rows.append(
        f"{name:14s} FD {abs(fd):.4f} TD {abs(td):.4f} ({ratio - 1:+.2%}, {dphase:+.2f} deg)"
    )
    assert abs(ratio - 1) < 0.03 and abs(dphase) < 5.0, rows[-1]


@pytest.mark.parametrize("period", [6.0, 8.0, 10.0])
def test_rm3_regular_waves_match_the_frequency_domain(rm3, period):
    model, rad = rm3
    t, q, p = run(model, rad, period)
    a = H / 2
    td = steady_amplitude(t, q, period, int(100 / period)) / a
    fd = model.response(2 * np.pi / period)
    heave, rel = model.coordinate("spar_floating_heave"), model.coordinate("pto_position")
    rows = [f"RM3 T = {period} s (per metre of wave amplitude)"]
    _check("float heave", td[heave] + td[rel], fd[heave] + fd[rel], rows)
    _check("spar heave", td[heave], fd[heave], rows)
    _check("relative heave", td[rel], fd[rel], rows)
    # prismatic PTO: mean absorbed power = damping x mean square relative velocity, and the
    # frequency-domain 1/2 B w^2 |X_rel|^2 a^2
    w = 2 * np.pi / period
    sel = t >= t[-1] - int(100 / period) * period
    u_rel = np.gradient(q[:, rel], t)
    b = model.B_pto[rel, rel]
    assert np.mean(p[sel, 0]) == pytest.approx(b * np.mean(u_rel[sel] ** 2), rel=0.01)
    assert np.mean(p[sel, 0]) == pytest.approx(0.5 * b * w**2 * abs(fd[rel] * a) ** 2, rel=0.03)
    print("\n".join(rows))


@pytest.mark.parametrize("period", [6.0, 8.0, 10.0, 12.0])
def test_oswec_regular_waves_match_the_frequency_domain(oswec, period):
    model, rad = oswec
    t, q, _ = run(model, rad, period)
    td = steady_amplitude(t, q, period, int(100 / period)) / (H / 2)
    fd = model.response(2 * np.pi / period)
    rows = [f"OSWEC T = {period} s (rad per metre of wave amplitude)"]
    _check("flap pitch", td[0], fd[0], rows)
    print("\n".join(rows))


def test_free_decay_periods_match_the_eigen_analysis(rm3, oswec):
    model, rad = oswec
    t, q, _ = run(model, rad, x0=[0.1], end=200.0)
    t_n = model.natural_periods()[0]
    t_d = model.damped_modes()[0][0]
    assert crossing_period(t, q[:, 0]) == pytest.approx(t_n, rel=0.01)  # zeta 0.02
    assert crossing_period(t, q[:, 0]) == pytest.approx(t_d, rel=0.002)
    model, rad = rm3
    pitch, heave = model.coordinate("spar_floating_pitch"), model.coordinate("spar_floating_heave")
    x0 = np.zeros(model.n_q)
    x0[pitch] = 0.05
    t, q, _ = run(model, rad, x0=x0, end=100.0)
    assert crossing_period(t, q[:, pitch]) == pytest.approx(15.585, rel=0.01)
    assert 15.585 == pytest.approx(model.natural_periods()[1], rel=1e-3)
    x0[:] = 0
    x0[heave] = 0.5
    t, q, _ = run(model, rad, x0=x0, end=150.0)
    periods, zetas = model.damped_modes()
    k = int(np.argmax(periods))  # the heave of both bodies together, zeta 0.37
    assert zetas[k] > 0.3
    assert crossing_period(t, q[:, heave]) == pytest.approx(periods[k], rel=0.01)


def test_quadratic_drag_member_against_the_describing_function(oswec):
    """A drag member on the flap (Cd 2, 400 m^2, surge, 2 m below the water line) resisting the
    water's velocity relative to it: the steady regular-wave pitch against the frequency-domain
    solution with the equivalent linear damping c_lin = 8/(3 pi) (1/2 rho Cd A) |S| (first
    harmonic of |s| s) on the relative velocity S = U - (-i w) g X, U = w a e^{kz} the deep-water
    Airy particle velocity at the point (k = w^2 / g), its drag excitation g c_lin U, iterated."""
    import copy

    from hydro_fmu.device.dynamics import load_point_map
    from hydro_fmu.device.file import DragMember

    model, rad = oswec
    dev = copy.deepcopy(model.device)
    point, cd, area = np.array([0.0, 0.0, -2.0]), 2.0, 400.0
    dev.bodies[0].drag = [DragMember(point, area, cd, np.array([[1.0, 0.0, 0.0]]))]
    m = build_device_model(dev)
    g = load_point_map(m, 0, point)[0]  # surge velocity of the point per coordinate rate
    c = 0.5 * 1000.0 * cd * area
    b0 = m.B_pto.copy()
    for period in (8.0, 12.0):
        w, a = 2 * np.pi / period, H / 2
        u_wave = w * a * np.exp(w**2 / 9.81 * point[2])
        x = m.response(w) * a
        for _ in range(60):
            c_lin = 8 / (3 * np.pi) * c * abs(u_wave - (-1j * w) * (g @ x))
            m.B_pto = b0 + c_lin * np.outer(g, g)
            x = 0.5 * x + 0.5 * (
                m.response(w) * a + np.linalg.solve(_impedance(m, w), g) * c_lin * u_wave
            )
        m.B_pto = b0.copy()
        t, q, _ = run(m, rad, period)
        td = steady_amplitude(t, q, period, int(150 / period))[0]
        assert abs(abs(m.response(w)[0] * a) / abs(x[0]) - 1) > 0.05  # the drag matters
        assert abs(td) == pytest.approx(abs(x[0]), rel=0.02)
        assert abs(np.degrees(np.angle(td / x[0]))) < 2.0


def _impedance(m, w):
    """The device's frequency-domain impedance -w^2 (M + A) - i w (B + B_pto) + C + K_pto."""
    return -(w**2) * (m.M + m.added_mass(w)) - 1j * w * (m.damping(w) + m.B_pto) + m.C + m.K_pto


def test_end_stop_static_balance(oswec):
    """A constant moment at the hinge pushes the flap past its end stop at 0.2 rad: it settles
    where C theta + k_s (theta - 0.2) = M (an external load through the load point)."""
    import copy

    from hydro_fmu.device.dynamics import DeviceDynamics

    model, rad = oswec
    dev = copy.deepcopy(model.device)
    pto = dev.joints[1].pto
    pto.damping, pto.end_stops, pto.end_stop_stiffness = 5e6, (-0.2, 0.2), 2e7
    m = build_device_model(dev)
    dyn = DeviceDynamics(m, internal_step=DT, radiation=rad)
    c, ks, moment = m.C[0, 0], 2e7, 0.3 * m.C[0, 0]
    for k in range(3000):
        dyn.step(k * DT, DT, {"hinge": [0.0, 0.0, 0.0, 0.0, moment, 0.0]})
    expected = (moment + 0.2 * ks) / (c + ks)
    assert expected > 0.2
    assert dyn.q[0] == pytest.approx(expected, rel=1e-3)
    assert dyn.pto_force()[0] == pytest.approx(-ks * (expected - 0.2), rel=1e-2)


def _pi_held(model, x_set):
    """OSWEC's flap held at ``x_set`` by a PI(D) with today's gain rule for the flaps:
    kp = 20 C, ki = 0.1 kp, kd = 2 0.7 sqrt((kp + C) (M + A_inf))."""
    import copy

    dev = copy.deepcopy(model.device)
    c = model.C[0, 0]
    inert = model.M[0, 0] + (model.J.T @ model.db.added_mass_inf @ model.J)[0, 0]
    kp = 20 * c
    pto = dev.joints[1].pto
    pto.held, pto.held_by, pto.held_position = True, "pi", x_set
    pto.held_gains = (kp, 0.1 * kp, 2 * 0.7 * np.sqrt((kp + c) * inert))
    return build_device_model(dev)


def test_pi_holds_the_set_angle_against_a_constant_moment(oswec):
    """The integral action removes the offset: under a constant hinge moment M the flap settles
    at the set angle exactly, the PTO torque the static balance C x_set - Q0 - M."""
    model, rad = oswec
    m = _pi_held(model, 0.1)
    assert m.n_q == 1  # the coordinate is kept (not a constraint)
    dyn = DeviceDynamics(m, internal_step=DT, radiation=rad)
    moment = 0.2 * m.C[0, 0]
    for k in range(8000):
        dyn.step(k * DT, DT, {"hinge": [0.0, 0.0, 0.0, 0.0, moment, 0.0]})
    assert dyn.q[0] == pytest.approx(0.1, abs=1e-6)
    assert abs(dyn.u[0]) < 1e-6
    balance = m.C[0, 0] * 0.1 - m.static_force[0] - moment
    assert dyn.pto_force()[0] == pytest.approx(balance, rel=1e-4)


@pytest.mark.parametrize("period", [8.0])
def test_pi_held_flap_in_waves_against_frequency_domain(oswec, period):
    """In regular waves the PI-held flap's small residual motion against the frequency-domain
    solution with the PI's impedance kp - i w kd + i ki / w (3 %, 5 deg)."""
    model, rad = oswec
    m = _pi_held(model, 0.0)
    fd = m.response(2 * np.pi / period)[0] * H / 2
    t, q, _ = run(m, rad, period)
    td = steady_amplitude(t, q, period, int(150 / period))[0]
    assert abs(fd) < 0.5 * abs(model.response(2 * np.pi / period)[0] * H / 2)  # it is held
    _check("PI-held pitch", td, fd, [])


@pytest.mark.independent
def test_locked_flap_holds_the_excitation():
    """OSWEC's flap locked (``locked``: today's held flaps) in regular waves (H 2.5 m, T 8 s,
    ramp 20 s): it does not move, and the lock's moment is the static moment it holds at rest
    plus the excitation, -(Q0 + Re(F_q e^{-i w t}) H/2), within 0.5 % of the frequency-domain
    excitation's amplitude (``DeviceModel.excitation``: the database's, interpolated) and 1 deg
    in phase (measured 1.00000, 0.000 deg: the lock adds nothing); the radiation memory stays at
    rest."""
    model = build_device_model("oswec")
    period, height = 8.0, 2.5
    dyn = DeviceDynamics(model, regular_waves(height, period, 0.0, 20.0), 0.1, locked=[0])
    t, tau = [], []
    for k in range(600):
        dyn.step(k * 0.1, 0.1)
        t.append(dyn.t)
        tau.append(dyn.lock_reaction()[0])
    t, tau = np.array(t), np.array(tau)
    assert np.all(dyn.q == 0.0) and np.all(dyn.u == 0.0)
    sel = t >= t[-1] - 4 * period - 1e-9
    w = 2 * np.pi / period
    q0 = model.static_force[0] if model.static_force is not None else 0.0
    c = 2 * np.trapezoid((tau[sel] + q0) * np.exp(1j * w * t[sel]), t[sel]) / (4 * period)
    fd = -model.excitation(w)[0] * height / 2
    print(f"lock moment {abs(c) / abs(fd):.5f} of the excitation, "
          f"{np.degrees(np.angle(c / fd)):+.3f} deg")  # fmt: skip
    assert np.all(dyn.X[dyn.ir] == 0.0)
    assert abs(abs(c) / abs(fd) - 1) < 0.005
    assert abs(np.degrees(np.angle(c / fd))) < 1.0
