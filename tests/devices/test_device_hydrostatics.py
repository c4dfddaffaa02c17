"""Nonlinear (exact) hydrostatics of device bodies from their hull meshes (device/hydrostatics.py)
against analytic prisms, capytaine's hydrostatic stiffness and the linear time domain."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hexsim_common.frames import rotation_about_axis
from hydro_fmu.device.dynamics import DeviceDynamics
from hydro_fmu.device.file import load_device
from hydro_fmu.device.hydrostatics import MeshHydrostatics, wetted_wrench
from hydro_fmu.device.model import build_device_model
from hydro_fmu.timedomain.waves import make_waves

RHO, G = 1000.0, 9.81


def box(length: float, width: float, height: float) -> np.ndarray:
    """(12, 3, 3) closed box centred at the origin, outward normals."""
    x, y, z = length / 2, width / 2, height / 2
    v = np.array([[sx * x, sy * y, sz * z] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = []
    for a, b, c, d in quads:
        tris += [(a, b, c), (a, c, d)]
    t = v[np.array(tris)]
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    flip = np.einsum("tc,tc->t", n, t.mean(axis=1)) < 0  # make the normals point outward
    t[flip] = t[flip][:, ::-1]
    return t


def cylinder(radius: float, height: float, n: int = 64) -> np.ndarray:
    """Closed vertical n-gon prism (circumradius ``radius``) centred at the origin, outward."""
    a = 2 * np.pi * np.arange(n) / n
    ring = np.c_[radius * np.cos(a), radius * np.sin(a), np.zeros(n)]
    lo, hi = ring - [0, 0, height / 2], ring + [0, 0, height / 2]
    tris = []
    for i in range(n):
        j = (i + 1) % n
        tris += [(lo[i], lo[j], hi[j]), (lo[i], hi[j], hi[i])]
        tris += [([0, 0, height / 2], hi[i], hi[j]), ([0, 0, -height / 2], lo[j], lo[i])]
    return np.array(tris)


@pytest.mark.independent
@pytest.mark.parametrize("heave", [-1.0, 0.0, 2.0])
@pytest.mark.parametrize("roll", [0.0, 0.05, 0.5])
def test_tilted_box_against_the_wall_sided_solution(heave, roll):
    """Box B 4 m wide, 10 m tall, centre at z = heave, rolled about x: the wetted section is
    the trapezoid below z' = w(y') = (-heave - y' sin roll) / cos roll (waterline on the walls):
    area B w0 + B H/2, y'_b = -tan(roll) B^3 / 12 / area, z'_b = (B w0^2 + tan^2 B^3/12 - B H^2/4)
    / (2 area). Buoyancy, its line of action and the moment about the origin within 1e-9."""
    length, b, h = 6.0, 4.0, 10.0
    R = rotation_about_axis([1.0, 0.0, 0.0], roll)
    t = np.array([0.0, 0.0, heave])
    w = wetted_wrench(box(length, b, h) @ R.T + t, np.zeros(3), RHO, G)
    tan, w0 = np.tan(roll), -heave / np.cos(roll)
    area = b * (w0 + h / 2)
    yb = -tan * b**3 / 12 / area
    zb = (b * w0**2 + tan**2 * b**3 / 12 - b * h**2 / 4) / (2 * area)
    cb = R @ [0.0, yb, zb] + t
    f = RHO * G * length * area
    np.testing.assert_allclose(w[:3], [0.0, 0.0, f], rtol=1e-12, atol=1e-9 * f)
    np.testing.assert_allclose(w[3:], np.cross(cb, [0.0, 0.0, f]), atol=1e-9 * f * b)


@pytest.mark.independent
@pytest.mark.parametrize("heave", [-2.0, 0.5, 4.0])
def test_vertical_cylinder_buoyancy_and_moment_about_an_offset_point(heave):
    """64-gon prism, circumradius 5 m, 8 m tall, centre at (1, -2, heave): buoyancy = rho g
    A_poly d (A_poly = n/2 r^2 sin(2 pi/n), d the draft), acting at (1, -2, -d/2); moment
    about (3, 1, -6) = (cb - p) x F (drafts 6, 3.5 and 0 m: just touching)."""
    r, h, n = 5.0, 8.0, 64
    c = np.array([1.0, -2.0, heave])
    p = np.array([3.0, 1.0, -6.0])
    w = wetted_wrench(cylinder(r, h, n) + c, p, RHO, G)
    d = np.clip(h / 2 - heave, 0.0, h)
    f = RHO * G * 0.5 * n * r**2 * np.sin(2 * np.pi / n) * d
    np.testing.assert_allclose(w[:3], [0.0, 0.0, f], atol=1e-9 * RHO * G * r**2 * h)
    cb = np.array([1.0, -2.0, -d / 2])
    np.testing.assert_allclose(w[3:], np.cross(cb - p, [0.0, 0.0, f]), atol=1e-8 * f + 1e-9)


def _free_body(name: str):
    """RM3's float or OSWEC's flap on a free joint to the ground (OSWEC's base stays fixed)."""
    dev = copy.deepcopy(load_device(name))
    k = 0 if name == "rm3" else 1
    if name == "rm3":
        dev.bodies = [dev.bodies[0]]
        dev.joints = [dev.joints[0]]
    j = dev.joints[k]
    j.type, j.parent, j.child, j.point, j.axis, j.pto = (
        "free",
        "ground",
        dev.bodies[0].name,
        None,
        None,
        None,
    )
    return build_device_model(dev)


def _refine(t: np.ndarray) -> np.ndarray:
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
    return np.concatenate(
        [np.stack(x, 1) for x in ([a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca])]
    )


def _capytaine_stiffness(tris, ref, cog, mass):
    import capytaine as cpt

    v = tris.reshape(-1, 3)
    _, first, inv = np.unique(np.round(v / 1e-7), axis=0, return_index=True, return_inverse=True)
    body = cpt.FloatingBody(
        mesh=cpt.Mesh(v[first], inv.reshape(-1, 3)),
        dofs=cpt.rigid_body_dofs(rotation_center=ref),
        center_of_mass=cog,
        mass=mass,
    )
    return body.compute_hydrostatic_stiffness(rho=RHO, g=G).values


@pytest.mark.independent
@pytest.mark.slow
@pytest.mark.parametrize("name, tol", [("rm3", 2e-3), ("oswec", 2e-4)])
def test_free_body_stiffness_against_capytaine_hydrostatics(name, tol):
    """RM3's float / OSWEC's flap as a free body: -dQ/dq at rest (central differences of the
    exact force, buoyancy + weight) against capytaine's compute_hydrostatic_stiffness of the
    same mesh (mass, cog given), all 36 entries. capytaine integrates with one point per face,
    so its figure converges to the exact one as the mesh is subdivided: max difference / max
    entry measured RM3 2.3 % on the shipped 516 triangles, 0.14 % subdivided 16x (0.035 % 64x);
    OSWEC flap 0.13 % on 1042, 0.008 % 16x. Asserted: 16x within ``tol``, at least 8x closer
    than unrefined, and ours unchanged by the subdivision (1e-9)."""
    model = _free_body(name)
    hs = MeshHydrostatics(model)
    K = hs.stiffness()
    ref, body = model.kin.reference_points[0], model.device.bodies[0]
    tris = hs.hulls[0].tris
    fine = _refine(_refine(tris))
    err = [
        np.abs(K - _capytaine_stiffness(t, ref, body.cog, model.masses[0])).max()
        for t in (tris, fine)
    ]
    scale = np.abs(K).max()
    assert err[1] < tol * scale
    assert err[1] < err[0] / 8
    coarse = wetted_wrench(tris, ref, RHO, G)
    np.testing.assert_allclose(wetted_wrench(fine, ref, RHO, G), coarse, atol=1e-9 * scale)


@pytest.mark.independent
def test_rm3_and_oswec_mesh_stiffness_near_the_database_restoring():
    """The meshes' linearization at rest against each device's linear C_q (database + gravity +
    the joints' geometric term): RM3 heave-type entries within 0.5 % (measured 0.27 %), pitch
    7 % (measured 6.9 %: the plate mesh displaces 911.6 m^3, WAMIT's spar 886.7); OSWEC's flap
    about its hinge within 0.5 % (measured 0.14 %, the buoyant flap's lever included)."""
    rm3 = build_device_model("rm3")
    K = MeshHydrostatics(rm3).stiffness()
    for i, j in ((1, 1), (1, 3), (3, 3)):
        assert K[i, j] == pytest.approx(rm3.C[i, j], rel=5e-3)
    assert K[2, 2] == pytest.approx(rm3.C[2, 2], rel=0.08)
    oswec = build_device_model("oswec")
    assert MeshHydrostatics(oswec).stiffness()[0, 0] == pytest.approx(oswec.C[0, 0], rel=5e-3)


@pytest.mark.independent
def test_large_heave_softens_as_the_float_geometry_says():
    """RM3's float is wall-sided (r 10 m) from z -2 to +2 m, a cone below and the deck above.
    The PTO coordinate's force (it lifts the float alone) against rho g (V(dz) - V(0)), V from
    the divergence-theorem volume of the posed mesh (``design.geometry.wet_integrals``, another
    code): within 1e-9; so exactly rho g A_w dz within +-2 m and short of it beyond (measured
    0.849 of it at +3 m: the cone emerges; 0.667 at -3 m: the deck is under)."""
    from hydro_fmu.design.geometry import wet_integrals

    model = build_device_model("rm3")
    hs = MeshHydrostatics(model)
    q0 = hs.generalized_force(np.zeros(4))
    tris = hs.hulls[0].tris
    v0, a_w = wet_integrals(tris)["volume"], wet_integrals(tris)["area"]
    for dz, ratio in ((-1.5, 1.0), (1.9, 1.0), (3.0, 0.849), (-3.0, 0.667)):
        f = hs.generalized_force(np.array([0.0, 0.0, 0.0, dz]))[3] - q0[3]
        dv = wet_integrals(tris + [0.0, 0.0, dz])["volume"] - v0
        assert f == pytest.approx(RHO * G * dv, rel=1e-9)
        assert f / (-RHO * G * a_w * dz) == pytest.approx(ratio, abs=2e-3)


def _run(model, mode, height, duration, rad=None, **start):
    waves = make_waves(1 if height else 0, height, 8.0, 0.0, 3.3, 1, 20.0, 1)
    dyn = DeviceDynamics(model, waves, 0.1, radiation=rad, hydrostatics=mode)
    for k, v in start.items():
        dyn.X[model.coordinate(k)] = v
    out = []
    for k in range(int(round(duration / 0.1))):
        dyn.step(k * 0.1, 0.1)
        out.append(dyn.q.copy())
    return dyn, np.array(out)


@pytest.mark.independent
def test_rm3_nonlinear_time_domain_small_and_large_motions():
    """RM3, regular waves H 0.1 m, T 8 s, 60 s: the nonlinear time domain equals the linear one
    with the mesh's own stiffness within 1e-4 of each coordinate's range (measured 6.8e-5: the
    residual is second order; the nonlinear model steps by RK4, the linear one exactly) and the
    database's linear model within 1.5 % on heave and PTO (the mesh's C differs by 0.3 %). A free
    decay of the PTO from +3 m (float lifted: the cone emerges, the restoring 0.849 of the linear
    one): it falls less in the first 0.5 s, by about
    that ratio (0.83..0.9; measured 0.868, the float back in the wall-sided range by then)."""
    model = build_device_model("rm3")
    dyn, qn = _run(model, "nonlinear", 0.1, 60.0)
    rad = dyn.rad
    mesh_linear = copy.copy(model)
    mesh_linear.C = dyn.hydrostatics.stiffness()
    _, qk = _run(mesh_linear, "linear", 0.1, 60.0, rad)
    _, ql = _run(model, "linear", 0.1, 60.0, rad)
    last = slice(-300, None)
    for i in range(4):
        span = np.ptp(qn[last, i])
        assert np.abs(qn[last, i] - qk[last, i]).max() < 1e-4 * span
    for i in (1, 3):
        span = np.ptp(qn[last, i])
        assert np.abs(qn[last, i] - ql[last, i]).max() < 1.5e-2 * span
    _, dn = _run(model, "nonlinear", 0.0, 0.5, rad, pto_position=3.0)
    _, dk = _run(mesh_linear, "linear", 0.0, 0.5, rad, pto_position=3.0)
    fall = (3.0 - dn[-1, 3]) / (3.0 - dk[-1, 3])
    assert 0.83 < fall < 0.9  # the force ratio at 3 m is 0.849; measured 0.864 at 0.5 s


@pytest.mark.independent
def test_oswec_nonlinear_time_domain_small_and_large_waves():
    """OSWEC, T 8 s (above its 19.4-s natural period): in H 0.2 m waves the nonlinear flap
    pitch equals the linear one with the mesh's stiffness within 2e-3 of its range (measured
    4e-4); the flap's restoring stiffens with the angle (1.315 x K theta at 0.4 rad), which
    brings the natural period nearer the wave's: in H 2.5 m waves the pitch range is larger
    than the linear one by 3-12 % (measured 6.7 %)."""
    model = build_device_model("oswec")
    dyn, qn = _run(model, "nonlinear", 0.2, 60.0)
    hs = dyn.hydrostatics
    k = dyn.hydrostatics.stiffness()[0, 0]
    rest = hs.generalized_force(np.zeros(1))[0]
    assert (hs.generalized_force(np.array([0.4]))[0] - rest) / (-k * 0.4) > 1.2
    mesh_linear = copy.copy(model)
    mesh_linear.C = dyn.hydrostatics.stiffness()
    _, qk = _run(mesh_linear, "linear", 0.2, 60.0, dyn.rad)
    last = slice(-300, None)
    span = np.ptp(qn[last, 0])
    assert np.abs(qn[last, 0] - qk[last, 0]).max() < 2e-3 * span
    _, qn = _run(model, "nonlinear", 2.5, 60.0, dyn.rad)
    _, qk = _run(mesh_linear, "linear", 2.5, 60.0, dyn.rad)
    assert 1.03 < np.ptp(qn[last, 0]) / np.ptp(qk[last, 0]) < 1.12


@pytest.mark.independent
def test_nonlinear_hydrostatics_refuse_a_moving_body_without_a_mesh():
    dev = copy.deepcopy(load_device("rm3"))
    dev.bodies[1].hydrostatics_mesh = None
    model = build_device_model(dev)
    with pytest.raises(HexsimInputErrors, match="spar.hydrostatics_mesh"):
        MeshHydrostatics(model)
    with pytest.raises(HexsimInputError, match="hydrostatics"):
        DeviceDynamics(build_device_model("oswec"), hydrostatics="exact")
    # a fixed body needs none: OSWEC's base
    oswec = load_device("oswec")
    oswec.bodies[1].hydrostatics_mesh = None
    assert len(MeshHydrostatics(build_device_model(oswec)).hulls) == 1


@pytest.mark.independent
@pytest.mark.parametrize("name", ["rm3", "oswec"])
def test_body_map_at_a_pose_against_differences_of_the_poses(name):
    """J(q) (``body_map_at``) at a large pose: reference-point velocities against central
    differences of the posed reference points, angular velocities against dR/dq R^T (1e-7);
    at q = 0 it is ``body_map``. RM3's float rides the pitched spar: its PTO axis turns."""
    kin = build_device_model(name).kin
    n = kin.n_q
    np.testing.assert_array_equal(kin.body_map_at(np.zeros(n)), kin.body_map())
    q = np.array([0.5, 1.0, 0.3, 2.0])[:n]
    J = kin.body_map_at(q).reshape(-1, 6, n)
    h = 1e-6
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        dr = (kin.reference_positions(q + e) - kin.reference_positions(q - e)) / (2 * h)
        np.testing.assert_allclose(J[:, 0:3, j], dr, atol=1e-7)
        for b, ((r1, _), (r0, _), (r, _)) in enumerate(
            zip(kin.poses(q + e), kin.poses(q - e), kin.poses(q), strict=True)
        ):
            w = (r1 - r0) / (2 * h) @ r.T
            np.testing.assert_allclose(J[b, 3:6, j], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-7)
