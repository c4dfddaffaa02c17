"""Our platform through its generated device file: the general device time-domain model gives
today's hydro dynamics (hydro_fmu.timedomain.dynamics) on the baseline, to round-off, with
today's defaults: Morison drag of the design's members and flaps (relative to the wave particle
velocity), the optimal flap damping, end stops, linear hydrostatics; the mooring table's loads
fed back from each model's own pose; today's held and PI flap modes and end-stop contact
(slow); today's exact hydrostatics on the design's prisms."""

import tomllib

import numpy as np
import pytest

from hydro_fmu.device.dynamics import DeviceDynamics
from hydro_fmu.device.model import build_device_model
from hydro_fmu.device.platform import platform_device
from hydro_fmu.io.bemio import BASELINE_FILE, load_baseline
from hydro_fmu.timedomain.assemble import build_dynamics


def test_platform_device_reproduces_todays_baseline_with_drag():
    """60 s of baseline-0deg (JONSWAP Hm0 2.85 m, Te 10.04 s, gamma 3.3, seed 1, ramp 50 s,
    0 deg; hydro step 0.02 s) with the mooring table: q and u within 1e-9 of their range; the
    Morison drag changes them by far more (so it is really reproduced)."""
    from fastmode.mooring import Mooring

    db = load_baseline()
    today = build_dynamics(
        db,
        wave_kind=2,
        wave_height=2.85,
        wave_period=10.04,
        wave_period_is_te=True,
        wave_heading=0.0,
        wave_gamma=3.3,
        wave_seed=1,
        ramp_time=50.0,
        internal_step=0.02,
    )  # today's FMU defaults: optimal damping, end stops, Morison drag on
    assert today.morison is not None and np.all(today.pto.stop_stiffness > 0)
    dev_file = platform_device(db, BASELINE_FILE, today.pto.damping, end_stops=True)
    model = build_device_model(dev_file, db)
    np.testing.assert_allclose(model.static_force, today.model.static_force, rtol=1e-12, atol=1e-9)

    def device():
        return DeviceDynamics(model, today.waves, internal_step=0.02, radiation=today.rad)

    dev, no_drag = device(), device()
    assert dev.drag.strips.n == today.morison.strips.n == 200
    no_drag.drag = None
    moor = Mooring()
    dt, worst, scale, drag_effect = 0.02, 0.0, np.zeros(18), 0.0
    for k in range(3000):
        today.step(k * dt, dt, moor.loads(today.X[:6]))
        for d in (dev, no_drag):
            d.step(k * dt, dt, {"reference_point": moor.loads(d.X[:6])})
        x = np.asarray(today.X[:18])
        worst = max(worst, float(np.abs(x - dev.X[:18]).max()))
        drag_effect = max(drag_effect, float(np.abs(x - no_drag.X[:18]).max()))
        scale = np.maximum(scale, np.abs(x))
    assert scale[2] > 0.5 and scale[6] > 0.05  # heave [m] and flap 1 [rad] really move
    assert worst < 1e-9 * scale.max()
    assert drag_effect > 1e-3 * scale.max()


def test_generated_platform_file_declares_todays_fmu(tmp_path):
    """``hexsim device platform`` writes a file that reads back with the design's 190 drag
    members, today's damping rule (optimal at the FMU's wave period), end stops and PI gains,
    and an [fmu] table publishing today's hydro FMU names."""
    from hydro_fmu.device.file import load_device
    from hydro_fmu.device.platform import pi_gains
    from orchestrator.cli import main

    out = tmp_path / "platform.toml"
    assert main(["device", "platform", "--out", str(out)]) == 0
    dev = load_device(out)
    assert sum(len(b.drag) for b in dev.bodies) == 190
    assert {m.type for m in dev.bodies[0].drag} == {"cylinder", "plane"}
    pto = dev.joints[1].pto
    assert (pto.damping, pto.optimal_period) == ("optimal", "wave_period")
    assert pto.end_stops is not None and pto.held_gains == pi_gains(load_baseline())[0]
    names = dev.fmu.names
    assert names["platform_motion_surge"] == "x" and names["hinge2_force"] == "flap2_pto_torque"
    assert dev.fmu.sources(["reference_point"]) == [
        ("aero", "reference_point"), ("moor", "reference_point")
    ]
    assert dev.fmu.parameters == {"internal_step": 0.02} and dev.fmu.jonswap_band == "peak"


def _restricted(rad, n):
    """Today's 9-coordinate radiation fit seen from the first n coordinates (flaps held: their
    velocities are zero, so the memory states are the same)."""
    import dataclasses

    fits = [f for f in rad.fits if f.i < n and f.j < n]
    kern = rad.conv_kernel[:, :n, :n]
    return dataclasses.replace(rad, b=rad.b[:, :n], c=rad.c[:n], conv_kernel=kern, fits=fits)


@pytest.mark.slow
@pytest.mark.parametrize("mode", [1, 2])
def test_held_flaps_reproduce_todays_pto_modes(mode):
    """Today's pto_mode 1 (flaps locked at 0: a constraint) and 2 (a PI(D) holding 0.1, -0.05,
    0.2 rad, today's gains) as ``held_by = "constraint"`` / ``"pi"`` in the device file: 30 s
    of baseline-0deg waves with the mooring table, q and u within 1e-9 of their range."""
    from fastmode.mooring import Mooring

    db = load_baseline()
    angles = [0.0, 0.0, 0.0] if mode == 1 else [0.1, -0.05, 0.2]
    today = build_dynamics(
        db, wave_kind=2, wave_height=2.85, wave_period=10.04, wave_period_is_te=True,
        ramp_time=50.0, internal_step=0.02, pto_mode=mode, pto_angle=angles,
    )  # fmt: skip
    p = today.pto
    gains = [(p.kp[i], p.ki[i], p.kd[i]) for i in range(3)] if mode == 2 else None
    held = ("constraint" if mode == 1 else "pi", angles, gains)
    model = build_device_model(platform_device(db, BASELINE_FILE, end_stops=True, held=held), db)
    n = model.n_q
    assert n == (6 if mode == 1 else 9)
    dev = DeviceDynamics(model, today.waves, 0.02, radiation=_restricted(today.rad, n))
    moor = Mooring()
    dt, worst, scale = 0.02, 0.0, 0.0
    for k in range(1500):
        today.step(k * dt, dt, moor.loads(today.X[:6]))
        dev.step(k * dt, dt, {"reference_point": moor.loads(dev.X[:6])})
        x = np.r_[today.X[:n], today.X[9 : 9 + n]]
        worst = max(worst, float(np.abs(x - np.r_[dev.q, dev.u]).max()))
        scale = max(scale, float(np.abs(x).max()))
    assert scale > 0.1
    assert worst < 1e-9 * scale
    if mode == 2:  # the flaps are held near their set angles, not at rest
        assert np.abs(dev.q[6:9] - angles).max() < 0.02


@pytest.mark.slow
def test_end_stop_bounce_against_todays_flaps():
    """Two flaps released 16 and 12 deg into today's end-stop buffers (66 and -62 deg; the
    Hunt-Crossley buffers engage at 50 deg; still water): the device's contact (RK4 sub-steps
    of its own rule) and today's (RK4 in the contact) follow each other within 0.02 deg over 5 s
    at the 0.02 s step (measured 0.004), both within 0.1 deg of today's at 0.002 s (0.036,
    0.040: the drag held over the step); at 0.002 s both take one RK4 step per contact step:
    the device within 1e-6 deg of today's (2e-12)."""
    db = load_baseline()
    q0 = np.zeros(9)
    q0[6], q0[7] = np.radians(66.0), np.radians(-62.0)

    def today_run(h):
        d = build_dynamics(db, wave_kind=0, pto_damping=[2e7] * 3, internal_step=h)
        d.reset(q0=q0)
        f = -d.model.static_force[:6]
        out = []
        for k in range(250):
            d.step(k * 0.02, 0.02, f)
            out.append(np.asarray(d.X[6:8]).copy())
        return d, np.array(out)

    today, ref02 = today_run(0.02)
    _, ref = today_run(0.002)
    model = build_device_model(platform_device(db, BASELINE_FILE, [2e7] * 3, end_stops=True), db)
    f = -today.model.static_force[:6]

    def device_run(h):
        dev = DeviceDynamics(model, internal_step=h, radiation=today.rad)
        dev.X[:9] = q0
        out = []
        for k in range(250):
            dev.step(k * 0.02, 0.02, {"reference_point": f})
            out.append(dev.X[6:8].copy())
        return np.array(out)

    dev02, dev002 = device_run(0.02), device_run(0.002)
    deg = np.degrees
    assert deg(np.abs(ref02).max()) > 60.0 and deg(np.abs(ref02[:, 0]).min()) < 30.0  # bounced
    assert deg(np.abs(dev02 - ref02).max()) < 0.02
    assert deg(np.abs(dev02 - ref).max()) < 0.1 and deg(np.abs(ref02 - ref).max()) < 0.1
    assert deg(np.abs(dev002 - ref).max()) < 1e-6


@pytest.mark.independent
def test_device_buffer_travel_matches_the_one_dof_buffer():
    """Flap 1 of the platform device (no drag, no PTO damping) entering its end-stop buffer at
    0.8 rad/s, 1 s in still water at the 0.02 s step: its travel into the buffer (today's
    FLAP_BUFFER from the generated file: 50 deg, n = 1.5, b = 10 s/rad) within 5 % of scipy's
    solve of the single degree of freedom with the flap's inertia with everything else free
    (1 / (M + A_inf)^-1_ii) and its hydrostatic restoring (the impact is short beside the
    hydrodynamic periods; measured 7.584 against 7.800 deg), and within 0.2 % of the device's
    own at 0.001 s (7.588 deg); the stop torque only pushes."""
    from scipy.integrate import solve_ivp

    from hydro_fmu.timedomain.pto import FLAP_BUFFER, buffer_push
    from tests.hydro.baseline_fit import baseline_radiation_cache

    db = load_baseline()
    today = build_dynamics(db, wave_kind=0, radiation_cache=baseline_radiation_cache())
    model = build_device_model(platform_device(db, BASELINE_FILE, [0.0] * 3, end_stops=True), db)
    hinge = model.device.joints[1].pto
    assert hinge.end_stops == (-FLAP_BUFFER.start, FLAP_BUFFER.start)
    assert hinge.end_stop_exponent == FLAP_BUFFER.exponent
    assert hinge.end_stop_stiffness == pytest.approx(today.pto.stop_stiffness[0], rel=1e-12)
    assert hinge.end_stop_damping == pytest.approx(today.pto.stop_damping[0], rel=1e-12)
    f = {"reference_point": -today.model.static_force[:6]}
    w0, start = 0.8, FLAP_BUFFER.start

    def run(h):
        dev = DeviceDynamics(model, internal_step=h, radiation=today.rad)
        dev.drag = None
        dev.X[6], dev.X[9 + 6] = start, w0
        theta, tau = [], []
        for k in range(int(round(1.0 / h))):
            dev.step(k * h, h, f)
            theta.append(dev.q[6])
            tau.append(dev.stop_force()[6])
        return np.array(theta), np.array(tau), dev

    theta, tau, dev = run(0.02)
    fine, _, _ = run(0.001)
    inertia, spring = 1.0 / dev.minv[6, 6], model.C[6, 6]
    k_s, c_s, n = hinge.end_stop_stiffness, hinge.end_stop_damping, hinge.end_stop_exponent

    def rhs(_t, y):
        return [y[1], (-buffer_push(y[0], y[1], k_s, c_s, n) - spring * (y[0] + start)) / inertia]

    def out(_t, y):
        return y[1]

    out.terminal, out.direction = True, -1.0
    sol = solve_ivp(rhs, (0, 1.0), [0.0, w0], rtol=1e-10, atol=1e-12, events=out, max_step=1e-3)
    d_ref = float(sol.y_events[0][0][0])
    over, over_fine = theta.max() - start, fine.max() - start
    print(f"travel {np.degrees(over):.4f} deg (0.001 s: {np.degrees(over_fine):.4f}), "
          f"one-DOF {np.degrees(d_ref):.4f} deg")  # fmt: skip
    assert over == pytest.approx(d_ref, rel=0.05)
    assert over == pytest.approx(over_fine, rel=0.002)
    assert np.all(tau[theta > start] <= 0) and np.all(tau[theta <= start] == 0) and tau.min() < 0
    assert theta[-1] < start  # it comes back out


def test_generated_buffer_keys_and_bad_exponent():
    """The generated file carries today's buffer keys; an exponent below 1 (a contact stiffness
    infinite at d = 0) or not a number is refused, naming the key."""
    import tomllib

    from hexsim_common.errors import HexsimInputErrors
    from hydro_fmu.device.file import device_from_dict
    from hydro_fmu.device.platform import platform_device_toml

    db = load_baseline()
    data = tomllib.loads(platform_device_toml(db, BASELINE_FILE.name, end_stops=True))
    pto = data["joints"][1]["pto"]
    assert set(pto) == {"end_stops", "end_stop_stiffness", "end_stop_damping", "end_stop_exponent"}
    for bad, why in ((0.5, "must be >= 1, got 0.5"), ("1.5", "must be a number")):
        pto["end_stop_exponent"] = bad
        with pytest.raises(HexsimInputErrors, match=f"hinge1.*end_stop_exponent: {why}"):
            device_from_dict(data, BASELINE_FILE.parent, source="test")


@pytest.mark.regression
def test_mesh_hydrostatics_on_the_prisms_match_todays_statics(tmp_path):
    """The device's nonlinear hydrostatics (``device.hydrostatics``: pressure integrated over the
    wetted triangles) on the platform file ``hexsim device platform`` writes (its design's
    prisms as STL meshes beside it, weighed with the design's mass model) and on the device the
    FMU regenerates from a database (the prisms in memory) give today's Q(q)
    (``design.hydrostatics``: buoyancy from the wetted volume and its centre, the mass model's
    weight) at single-axis poses, a heave + flap and a roll + pitch pose within 1e-12 of the
    largest entry; the file's rest balance is the meshes' own (today's Q(0), 272 N off the
    database's Q0 in heave)."""
    from hydro_fmu.design.hydrostatics import HydrostaticModel
    from hydro_fmu.design.platform import design_from_dict
    from hydro_fmu.device.file import load_device
    from hydro_fmu.device.hydrostatics import MeshHydrostatics
    from hydro_fmu.device.platform import write_platform_device

    db = load_baseline()
    today = HydrostaticModel(design_from_dict(tomllib.loads(db.design_toml), "database design"))
    path = write_platform_device(db, BASELINE_FILE.as_posix(), tmp_path / "platform.toml")
    written = load_device(path)
    assert written.hydrostatics_rest == "mesh"
    assert sorted(p.name for p in tmp_path.glob("*.stl")) == [
        "platform_flap1.stl", "platform_flap2.stl", "platform_flap3.stl", "platform_platform.stl"
    ]  # fmt: skip
    in_memory = platform_device(db, BASELINE_FILE, fmu_interface=True, hulls=True)
    assert in_memory.hydrostatics_rest == "mesh"
    poses = [np.zeros(9)] + [np.eye(9)[i] * s for i, s in
                             ((2, 0.5), (2, -1.0), (3, 0.05), (4, 0.05), (5, 0.1), (6, 0.3),
                              (7, -0.2), (0, 2.0))]  # fmt: skip
    poses += [np.r_[0, 0, 0.3, 0, 0, 0, 0.2, 0, 0], np.r_[0, 0, 0, 0.03, 0.04, 0, 0, 0, 0]]
    for dev in (written, in_memory):
        for j in dev.joints:
            if j.pto is not None:
                j.pto.damping = 0.0
        mesh = MeshHydrostatics(build_device_model(dev, db))
        for q in poses:
            ref = today.generalized_force(q)
            assert np.abs(mesh.generalized_force(q) - ref).max() < 1e-12 * np.abs(ref).max(), q
    q0 = build_device_model(in_memory, db).static_force
    assert today.generalized_force(np.zeros(9))[2] - q0[2] == pytest.approx(272.07, abs=0.1)


@pytest.mark.regression
@pytest.mark.parametrize("hs", [1, 2])
def test_platform_device_nonlinear_hydrostatics_as_todays(hs):
    """Today's ``hydrostatics`` 1 (exact statics once per RK4 sub-step, continued over its
    stages) and 2 (at every stage) against the device's (``statics_update`` "step", "stage") on
    its design's prisms: still water, flaps locked at 0.3, -0.4, 0.2 rad, the platform started
    rolling, pitching and yawing (0.02, -0.03, 0.05 rad/s: the Euler-angle rates' coupling),
    the rest load -Q0 held, 10 s at 0.02 s: q and u within 1e-9 of their range (measured
    ~1e-13); the linear hydrostatics differ by more than 1e-2 of it."""
    db = load_baseline()
    angles = np.array([0.3, -0.4, 0.2])
    u0 = np.r_[0, 0, 0, 0.02, -0.03, 0.05, 0, 0, 0]
    today = build_dynamics(db, internal_step=0.02, hydrostatics=hs, pto_mode=1,
                           pto_angle=tuple(angles), wave_kind=0)  # fmt: skip
    today.reset(u0=u0)
    dev = platform_device(db, BASELINE_FILE, fmu_interface=True, hulls=True)
    for j in dev.joints:
        if j.pto is not None:
            j.pto.damping, j.pto.end_stops = 0.0, None
    model = build_device_model(dev, db)
    runs = []
    for mode in ("nonlinear", "linear"):
        d = DeviceDynamics(model, None, 0.02, radiation=today.rad, hydrostatics=mode,
                           locked=[6, 7, 8], statics_update="stage" if hs == 2 else "step")
        d.X[6:9], d.X[9:18] = angles, u0
        runs.append(d)
    f = -today.model.static_force[:6]
    rec = np.zeros((3, 501, 18))
    rec[:, 0] = today.X[:18], runs[0].X[:18], runs[1].X[:18]
    for k in range(500):
        today.step(k * 0.02, 0.02, f)
        for d in runs:
            d.step(k * 0.02, 0.02, {"reference_point": f})
        rec[:, k + 1] = today.X[:18], runs[0].X[:18], runs[1].X[:18]
    span = np.maximum(np.ptp(rec[0], axis=0), 1e-12)
    assert np.all(np.abs(rec[1] - rec[0]).max(axis=0) <= 1e-9 * span)
    assert (np.abs(rec[2] - rec[0]).max(axis=0) / span)[[2, 3, 4, 5]].min() > 1e-2
