"""The vectorised and inlined fast paths give the same numbers as the plain scalar versions."""

import math

import numpy as np
import pytest


def test_lookup_many_is_bit_identical_to_lookup(tables):
    rng = np.random.default_rng(0)
    tsr = rng.uniform(tables.grid_tsr[0] - 2, tables.grid_tsr[-1] + 2, 9000)
    pitch = rng.uniform(tables.grid_pitch[0] - 0.1, tables.grid_pitch[-1] + 0.1, 9000)
    tsr[:40] = tables.grid_tsr[rng.integers(0, tables.ntsr, 40)]  # on grid nodes and edges
    pitch[:40] = tables.grid_pitch[rng.integers(0, tables.np_, 40)]
    tsr[40], pitch[40] = tables.grid_tsr[-1], tables.grid_pitch[-1]
    cp, ct = tables.lookup_many(tsr, pitch)
    ref = np.array([tables.lookup(a, b) for a, b in zip(tsr, pitch, strict=True)])
    assert np.array_equal(cp, ref[:, 0]) and np.array_equal(ct, ref[:, 1])
    # broadcasting: a TSR column against a pitch row
    cp2, ct2 = tables.lookup_many(tsr[:50, None], pitch[None, :70])
    assert cp2.shape == (50, 70)
    ref2 = [[tables.lookup(a, b)[1] for b in pitch[:70]] for a in tsr[:50]]
    assert np.array_equal(ct2, np.array(ref2))


def _turbulence_one_frequency_at_a_time(mean, ti, hub_height, seed, duration, dt, width, n):
    """The generator's coefficients with the original frequency-by-frequency loop (reference)."""
    import math

    from turbine_fmu.wind import iec_lengths, kaimal_spectrum

    nt = int(round(duration / dt))
    nt += nt % 2
    half = width / 2
    ys = np.linspace(-half, half, n)
    zs = hub_height + np.linspace(-half, half, n)
    Y, Z = np.meshgrid(ys, zs, indexing="ij")
    y, z = Y.ravel(), Z.ravel()
    sigma = ti * mean
    lu, lc = iec_lengths(hub_height)
    f = np.fft.rfftfreq(nt, dt)[1:]
    df = 1.0 / (nt * dt)
    amp = np.sqrt(kaimal_spectrum(f, sigma, mean, lu) * df / 2)
    dist = np.hypot(y[:, None] - y[None, :], z[:, None] - z[None, :])
    rng = np.random.default_rng(seed)
    coeff = np.zeros((f.size + 1, y.size), dtype=complex)
    phases = np.exp(2j * np.pi * rng.random((f.size, y.size)))
    dmin = dist[dist > 0].min()
    for i, fi in enumerate(f):
        if math.exp(-12 * fi * dmin / mean) < 1e-6:
            coeff[i + 1 :] = amp[i:, None] * phases[i:]
            break
        coh = np.exp(-12 * np.sqrt((fi * dist / mean) ** 2 + (0.12 * dist / lc) ** 2))
        L = np.linalg.cholesky(coh + 1e-10 * np.eye(y.size))
        coeff[i + 1] = amp[i] * (L @ phases[i])
    coeff[-1] = coeff[-1].real
    fluct = np.fft.irfft(coeff, n=nt, axis=0) * nt
    hub = np.argmin(np.hypot(y, z - hub_height))
    fluct *= sigma / fluct[:, hub].std()
    return (mean + fluct).reshape(nt, n, n)


def test_blocked_turbulence_is_bit_identical_to_the_frequency_loop():
    from turbine_fmu.wind import generate_turbulence

    for mean, seed, dur, n in ((11.35, 1, 200.0, 9), (6.0, 4, 100.0, 5)):
        w = generate_turbulence(mean, 0.15, 90.0, seed, duration=dur, dt=0.1, width=140.0, n=n)
        ref = _turbulence_one_frequency_at_a_time(mean, 0.15, 90.0, seed, dur, 0.1, 140.0, n)
        assert np.array_equal(w.u, ref)
        assert w.frame(7) == ref[7].ravel().tolist()


def test_sample_points_is_bit_identical_to_sample():
    from turbine_fmu.wind import generate_turbulence

    w = generate_turbulence(10.0, 0.1, 90.0, 2, duration=30.0, n=5, width=100.0)
    rng = np.random.default_rng(3)
    ys = rng.uniform(-70, 70, 400).tolist() + [-50.0, 50.0, 0.0]  # outside, edges, inside
    zs = rng.uniform(20, 160, 400).tolist() + [40.0, 140.0, 90.0]
    for t in (0.0, 1.234, 29.99, 45.0):
        fa, fb, a = w.frame_weights(t)
        got = w.sample_points(fa, fb, a, ys, zs)
        assert got == [w.sample(fa, fb, a, y, z) for y, z in zip(ys, zs, strict=True)]


def _tower_runs_alike() -> None:
    """TowerDynamics.step_loads (compiled where the library loads, and in Python) against
    forces + advance + base_moments, bit for bit, over 60 steps of random forcing."""
    from turbine_fmu.spec import TurbineSpec
    from turbine_fmu.tower_dynamics import TowerDynamics, tube_modes

    s = TurbineSpec()
    fa_modes, ss_modes = tube_modes(s), tube_modes(s, side_side=True)
    fused, plain = TowerDynamics(fa_modes, ss_modes), TowerDynamics(fa_modes, ss_modes)
    python = TowerDynamics(fa_modes, ss_modes)
    python._kernel = None  # step_loads in Python
    rng = np.random.default_rng(5)
    for k in range(60):
        h = 0.0 if k in (0, 30) else (0.02 if k < 40 else 0.01)  # the start; an evaluation only
        e = rng.normal(size=11).tolist()
        c_hub = 0.0 if k % 7 == 0 else 2e5 * abs(e[7])
        fa = (e[0], 0.1 * e[1], 7e5 * e[2], 1e6 * e[3], 3e3 * e[4], 42.0, c_hub, 1.96)
        ss = (e[5], 0.1 * e[6], 1e4 * e[8], 1e5 * e[9], 1e3 * e[10])
        got = fused.step_loads(h, fa, ss, 9.81 + e[0])
        plain.advance(plain.forces(0, *fa), plain.forces(1, *ss, fa[5]), h)
        assert repr(got) == repr(plain.base_moments(9.81 + e[0]))
        assert repr(python.step_loads(h, fa, ss, 9.81 + e[0])) == repr(got)
        assert repr((fused.q, fused.v, fused.f)) == repr((plain.q, plain.v, plain.f))
        assert repr((python.q, python.v, python.f)) == repr((plain.q, plain.v, plain.f))


def test_tower_step_loads_is_bit_identical_to_forces_advance_and_base_moments():
    _tower_runs_alike()


def _field_and_points():
    from turbine_fmu.wind import WindField, generate_turbulence

    w = generate_turbulence(10.0, 0.1, 90.0, 2, duration=30.0, n=5, width=100.0)
    once = WindField(w.u[:40], w.dt, w.y0, w.dy, w.z0, w.dz, periodic=False)  # clamped in time
    rng = np.random.default_rng(4)
    ys = rng.uniform(-70, 70, 300).tolist() + [-50.0, 50.0, 0.0, 50.0]  # outside, edges, inside
    zs = rng.uniform(20, 160, 300).tolist() + [40.0, 140.0, 90.0, 40.0]
    return (w, once), ys, zs


def _same_as_python(field, ys, zs) -> None:
    for t in (0.0, 1.234, 3.9, 29.99, 45.0, -2.0):
        got = field.sample_at(t, ys, zs)
        assert repr(got) == repr(field.sample_points(*field.frame_weights(t), ys, zs)), t
    with pytest.raises(ValueError):  # a NaN coordinate: the Python sampler's error
        field.sample_at(1.0, [0.0, math.nan], [90.0, 90.0])


def test_compiled_wind_sampler_is_bit_identical_to_sample_points():
    """The prebuilt libraries (Linux x86-64) load; the sampler gives the Python sampler's
    numbers, bit for bit (the tower step: the test above)."""
    import platform
    import sys

    if (sys.platform, platform.machine()) != ("linux", "x86_64"):
        pytest.skip("the prebuilt sampler is for Linux x86-64")
    fields, ys, zs = _field_and_points()
    for field in fields:
        assert field._kernel is not None, "turbine_fmu/kernels/binaries/linux64 not loaded"
        _same_as_python(field, ys, zs)
    from turbine_fmu.kernels import tower_stepper

    assert tower_stepper() is not None


def test_kernels_built_from_their_sources_are_bit_identical(tmp_path, monkeypatch):
    """The C sources as they are now (not only the prebuilt binaries) give the same numbers."""
    import ctypes
    import shutil

    from turbine_fmu import kernels
    from turbine_fmu.kernels.build import build

    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    libs = build("gcc", tmp_path)
    fn = ctypes.CDLL(str(libs["wind_sample"])).hx_sample_points
    fn.argtypes, fn.restype = kernels.wind_sampler().argtypes, ctypes.c_int
    step = ctypes.CDLL(str(libs["tower_modes"])).hx_tower_step
    step.argtypes, step.restype = kernels.tower_stepper().argtypes, None
    monkeypatch.setitem(kernels._loaded, "wind_sample", fn)
    monkeypatch.setitem(kernels._loaded, "tower_modes", step)
    fields, ys, zs = _field_and_points()
    for field in fields:
        assert field._kernel is fn
        _same_as_python(field, ys, zs)
    _tower_runs_alike()  # (the tower built after the patch: its step is the fresh library's)
