"""Hydrostatics: analytic box and cylinder, capytaine's own hydrostatics, the baseline system."""

import numpy as np
import pytest

from hydro_fmu.design.geometry import box_prism, build_geometry, cylinder_prism
from hydro_fmu.design.hydrostatics import HydrostaticModel, RigidBody
from hydro_fmu.design.mass import allocate
from hydro_fmu.design.platform import baseline

RHO, G = 1025.0, 9.81


def box(L=10.0, B=6.0, T=3.0, F=2.0):
    return box_prism(L, B, -T, F)


def cylinder(R=4.0, T=5.0, F=2.0, n=96):
    return cylinder_prism(R, -T, F, n)


def test_box_analytic():
    L, B, T, zg = 10.0, 6.0, 3.0, -1.0
    V = L * B * T
    body = RigidBody(box(L, B, T).triangles(), RHO * V, (0, 0, zg))
    s = body.state()
    assert s["V"] == pytest.approx(V, rel=1e-12)
    assert s["cob"] == pytest.approx([0, 0, -T / 2], abs=1e-12)
    assert s["area"] == pytest.approx(L * B, rel=1e-12)
    gm_t = B**2 / (12 * T) - T / 2 - zg
    gm_l = L**2 / (12 * T) - T / 2 - zg
    assert s["gm_trans"] == pytest.approx(gm_t, rel=0.005)
    assert s["gm_long"] == pytest.approx(gm_l, rel=0.005)
    C = body.stiffness()
    assert C[2, 2] == pytest.approx(RHO * G * L * B, rel=0.005)
    assert C[3, 3] == pytest.approx(RHO * G * V * gm_t, rel=0.005)
    assert C[4, 4] == pytest.approx(RHO * G * V * gm_l, rel=0.005)


def test_vertical_cylinder_analytic():
    R, T, zg = 4.0, 5.0, -1.0
    V = np.pi * R**2 * T
    body = RigidBody(cylinder(R, T).triangles(), RHO * V, (0, 0, zg))
    s = body.state()
    assert s["V"] == pytest.approx(V, rel=0.005)
    assert s["cob"][2] == pytest.approx(-T / 2, rel=0.005)
    assert s["area"] == pytest.approx(np.pi * R**2, rel=0.005)
    gm = R**2 / (4 * T) - T / 2 - zg
    assert s["gm_trans"] == pytest.approx(gm, rel=0.005)
    assert s["gm_long"] == pytest.approx(gm, rel=0.005)
    assert body.stiffness()[2, 2] == pytest.approx(RHO * G * np.pi * R**2, rel=0.005)


@pytest.mark.parametrize("roll_deg, pitch_deg", [(15.0, 0.0), (0.0, -20.0), (10.0, 25.0)])
def test_rotated_body_vs_capytaine(roll_deg, pitch_deg):
    import capytaine as cpt

    from hydro_fmu.design.hydrostatics import _rot_batch
    from hydro_fmu.design.meshes import _mesh_from_panels, prism_panels

    prism = box(12.0, 8.0, 3.0, 3.0)
    cog = np.array([0.3, -0.2, -1.0])
    body = RigidBody(prism.triangles(), 2.0e5, cog)
    pose = np.array([0, 0, 0, np.radians(roll_deg), np.radians(pitch_deg), 0.0])
    s = body.state(pose)
    R = _rot_batch(pose[None, 3:6])[0]
    # capytaine's panel quadrature converges to the exact values as O(h^2): 0.25 m panels
    mesh = _mesh_from_panels([p @ R.T for p in prism_panels(prism, 0.25)], "box")
    fb = cpt.FloatingBody(mesh=mesh, center_of_mass=R @ cog, mass=2.0e5)
    hs = fb.compute_hydrostatics(rho=RHO, g=G)
    assert s["V"] == pytest.approx(hs["disp_volume"], rel=1e-6)
    assert s["cob"] == pytest.approx(hs["center_of_buoyancy"], abs=2e-3)
    assert s["area"] == pytest.approx(hs["waterplane_area"], rel=1e-6)
    # capytaine takes the waterplane moments about the axes through the origin
    assert s["gm_origin_trans"] == pytest.approx(hs["transversal_metacentric_height"], rel=0.005)
    assert s["gm_origin_long"] == pytest.approx(hs["longitudinal_metacentric_height"], rel=0.005)


def test_free_box_stiffness_vs_capytaine():
    import capytaine as cpt

    from hydro_fmu.design.meshes import _mesh_from_panels, prism_panels

    prism = box(10.0, 6.0, 3.0, 2.0)
    V = 180.0
    cog = np.array([0.0, 0.0, -0.5])
    body = RigidBody(prism.triangles(), RHO * V, cog)
    mesh = _mesh_from_panels(prism_panels(prism, 0.5), "box")
    fb = cpt.FloatingBody(
        mesh=mesh,
        dofs=cpt.rigid_body_dofs(rotation_center=(0, 0, 0)),
        center_of_mass=cog,
        mass=RHO * V,
    )
    K = fb.immersed_part().compute_hydrostatic_stiffness(rho=RHO, g=G).values
    C = body.stiffness()
    scale = np.abs(K).max()
    assert np.abs(C - K).max() < 0.005 * scale


@pytest.fixture(scope="module")
def model():
    return HydrostaticModel(baseline())


def test_still_water_equilibrium_all_coordinates(model):
    Q = model.generalized_force(np.zeros(9)) + model.mooring_pull_vector()
    rgV = model.rho_g * model.state(np.zeros(9))["V"]
    assert np.all(np.abs(Q) < 1e-6 * rgV)  # forces [N] and moments [N m per m of arm]


def _prisms_cob_z(design) -> tuple[float, float]:
    """(V, z_B) at rest by hand: every wetted part is a vertical prism, so each contributes its
    plan area x wetted height, with its centroid at mid-height of the wetted part."""
    g = build_geometry(design)
    v = zv = 0.0
    for prisms in g.bodies:
        for p in prisms:
            top = min(p.z1, 0.0)
            if top > p.z0:
                v += p.plan_area * (top - p.z0)
                zv += p.plan_area * (top - p.z0) * (p.z0 + top) / 2
    return v, zv / v


@pytest.mark.independent
def test_baseline_hydrostatics(model):
    s = model.state(np.zeros(9))
    assert s["area"] == pytest.approx(3 * 25 * 5.5 + np.pi / 4 * 5.5**2, rel=1e-3)  # 436 m2
    # waterplane inertia by hand: three 25 x 5.5 m flap sections centred on the apothem
    # a = 24.88 m at azimuths phi = 180, 300, 60 deg (5.5 m along the normal), and the column:
    # I_yy = sum [25 5.5^3/12 cos^2 phi + 5.5 25^3/12 sin^2 phi + 137.5 (a cos phi)^2] + pi d^4/64
    #      = 1.5 (346.6 + 7161.5 + 137.5 x 619.1) + 44.9 = 1.390e5 m4 (baseline.md: 1.39e5)
    a, phi = baseline().apothem, np.radians([180.0, 300.0, 60.0])
    c2, s2 = np.cos(phi) ** 2, np.sin(phi) ** 2
    i_yy = np.sum(25 * 5.5**3 / 12 * c2 + 5.5 * 25**3 / 12 * s2 + 25 * 5.5 * a**2 * c2)
    i_yy += np.pi * 5.5**4 / 64
    assert s["I_yy"] == pytest.approx(i_yy, rel=1e-4) and i_yy == pytest.approx(1.39e5, rel=1e-3)
    assert s["I_xx"] == pytest.approx(s["I_yy"], rel=1e-9)  # three-fold symmetry
    # centre of buoyancy: flaps 3 x 2285 m3 at -8.31 m, pontoon layer at -19.5 m, column: -9.31 m
    v, z_b = _prisms_cob_z(baseline())
    assert s["V"] == pytest.approx(v, rel=1e-6)
    assert s["cob_total"][2] == pytest.approx(z_b, abs=1e-4)
    assert z_b == pytest.approx(-9.31, abs=0.01)
    assert s["gm_long"] > 0 and s["gm_trans"] > 0
    assert s["gm_long"] == pytest.approx(18.0, abs=1.0)  # baseline.md: about 18 m


def test_stiffness_with_flaps_locked_is_rho_g_V_GM(model):
    s = model.state(np.zeros(9))
    C = model.linear_stiffness()
    rgV = model.rho_g * s["V"]
    assert C[2, 2] == pytest.approx(model.rho_g * s["area"], rel=1e-6)  # K33 = rho g A_w
    # exactly, the weight is rho g V - F_moor: C55 = rho g V GM_L + F_moor z_G
    zG = s["cog_total"][2]
    assert C[4, 4] == pytest.approx(
        rgV * s["gm_long"] + model.mass_props.mooring_target * zG, rel=1e-6
    )
    assert C[3, 3] == pytest.approx(
        rgV * s["gm_trans"] + model.mass_props.mooring_target * zG, rel=1e-6
    )
    assert C[4, 4] / rgV == pytest.approx(s["gm_long"], rel=0.01)
    assert np.allclose(C, C.T, atol=1e-6 * np.abs(C).max())  # conservative at equilibrium


def test_flap_hinge_stiffness_analytic(model):
    d = baseline()
    mp = model.mass_props
    C = model.linear_stiffness()
    zh = d.z_hinge
    V_f = d.l_f * d.w_f * (-zh)
    I_f = d.l_f * d.w_f**3 / 12  # waterplane of the flap about its hinge line
    k = model.rho_g * (I_f + V_f * (zh / 2 - zh)) - mp.mass[1] * d.g * (mp.cog[1, 2] - zh)
    for i in range(3):
        assert C[6 + i, 6 + i] == pytest.approx(k, rel=1e-6)
    # baseline.md's hand estimate is for 2 cm walls (3 cm: 1.44e8, the flap's cog higher)
    mp2 = allocate(d.with_walls(0.02))
    k2 = model.rho_g * (I_f + V_f * (zh / 2 - zh)) - mp2.mass[1] * d.g * (mp2.cog[1, 2] - zh)
    assert k2 == pytest.approx(1.6e8, rel=0.05)


def test_generalized_force_is_minus_gradient_of_potential(model):
    """Q = J^T F_24 against -dU/dq, U = sum m g z_G - rho g int_sub z dV (no platform rotation,
    where the Euler rates are the angular velocity)."""
    mp = model.mass_props

    def U(q):
        s = model.state(q)
        return float(
            np.sum(mp.mass * model.design.g * s["cog"][:, 2])
            - model.rho_g * np.sum(s["volume"] * s["cob"][:, 2])
        )

    q = np.array([0.5, -0.3, 0.4, 0.0, 0.0, 0.0, 0.3, -0.4, 0.2])
    Q = model.generalized_force(q)
    h = 1e-5
    for j in range(9):
        dq = np.zeros(9)
        dq[j] = h
        grad = (U(q + dq) - U(q - dq)) / (2 * h)
        assert -grad == pytest.approx(Q[j], abs=1e-6 * model.rho_g * 8000)


def test_body_stiffness_blocks_vs_capytaine():
    from hydro_fmu.design.hydrostatics import body_stiffness_matrices
    from hydro_fmu.design.mass import allocate
    from hydro_fmu.design.meshes import floating_bodies

    d = baseline()
    mp = allocate(d)
    K = body_stiffness_matrices(d, mp)
    for b, body in enumerate(floating_bodies(d, resolution="default", mass_props=mp)):
        Kc = body.compute_hydrostatic_stiffness(rho=d.rho_water, g=d.g).values
        assert np.abs(K[b] - Kc).max() < 0.005 * np.abs(Kc).max()


def test_bad_q_is_refused(model):
    from hexsim_common.errors import HexsimInputError

    with pytest.raises(HexsimInputError) as e:
        model.generalized_force([0.0, 1.0])
    assert e.value.field == "q"
    with pytest.raises(HexsimInputError):
        model.generalized_force([np.nan] * 9)


@pytest.mark.parametrize(
    "q_deg",
    [
        (0, 0, 0, 5, 15, 0, 30, -40, 10),
        (0, 0, 0, 0, -25, 0, -20, 35, 45),
        (0, 0, 0, 0, 0, 0, 60, 60, -30),
    ],
)
def test_posed_system_vs_capytaine(model, q_deg):
    """The whole system posed (kinematics), meshed (meshes.py) and handed to capytaine's
    hydrostatics, against the exact clipped-prism integrals."""
    import capytaine as cpt

    from hydro_fmu.design.meshes import submerged_meshes

    q = np.radians(np.asarray(q_deg, dtype=float))
    s = model.state(q)
    meshes = [m for m in submerged_meshes(baseline(), q, resolution=1.0) if m.nb_faces]
    whole = meshes[0].join_meshes(*meshes[1:])
    fb = cpt.FloatingBody(mesh=whole, center_of_mass=s["cog_total"], mass=1.0)
    assert fb.disp_volume == pytest.approx(s["V"], rel=1e-3)
    assert fb.waterplane_area == pytest.approx(s["area"], rel=3e-3)
    assert fb.center_of_buoyancy == pytest.approx(s["cob_total"], abs=0.02)
    gm_o = fb.longitudinal_metacentric_height
    assert gm_o == pytest.approx(s["gm_origin_long"], abs=0.01 * abs(s["gm_origin_long"]) + 0.05)


def test_generalized_force_with_platform_rotation_matches_potential(model):
    """At a pose with roll, pitch and yaw, Q is conjugate to u = (v, omega, theta_dot): the
    gradient of the potential in q maps to it through the Euler-rate matrix T (omega = T dq)."""
    from hexsim_common.frames import euler_rates_to_omega

    mp = model.mass_props

    def U(q):
        s = model.state(q)
        return float(
            np.sum(mp.mass * model.design.g * s["cog"][:, 2])
            - model.rho_g * np.sum(s["volume"] * s["cob"][:, 2])
        )

    q = np.array([0.3, 0.2, -0.5, 0.08, -0.12, 0.4, -0.2, 0.5, 0.1])
    Qu = model.generalized_force(q)
    T = euler_rates_to_omega(*q[3:6])
    expected = np.concatenate([Qu[:3], T.T @ Qu[3:6], Qu[6:]])
    h = 1e-5
    for j in range(9):
        dq = np.zeros(9)
        dq[j] = h
        grad = (U(q + dq) - U(q - dq)) / (2 * h)
        assert -grad == pytest.approx(expected[j], abs=1e-6 * model.rho_g * 8000)


@pytest.mark.parametrize(
    "changes",
    [
        {"z_dr": -16.0},
        {"l_s": 22.984},
        {"l_f": 30.0, "h_f": 26.4},
        {"platform_mass_fraction": 0.48, "ballast_flaps": "water"},
        {"w_xy": 2.4, "w_z": 0.8, "d_c": 6.6, "l_t": 93.12},
    ],
)
def test_still_water_equilibrium_other_designs(changes):
    """The allocation balances every coordinate for any valid design (sensitivity levels)."""
    m = HydrostaticModel(baseline().replace(**changes))
    Q = m.generalized_force(np.zeros(9)) + m.mooring_pull_vector()
    rgV = m.rho_g * m.state(np.zeros(9))["V"]
    assert np.all(np.abs(Q) < 1e-6 * rgV)
