"""Our platform as a device: its device file generated from the design's hydro database.

Four bodies over the database's four (platform, flap1..3): the platform on a free joint to the
ground at the origin (coordinates ``platform_motion_surge`` .. ``_yaw`` = today's x .. yaw), each
flap on a revolute joint to the platform through its hinge midpoint along its hinge axis
(``hinge1_angle`` .. = theta1..3); masses, centres of gravity and inertias from the database's
mass matrices (which the design's mass model made). The joint tree gives today's 24 -> 9 map
(``kinematics.body_jacobian`` at q = 0). A load point ``reference_point`` at the origin is where
the turbine and mooring loads enter. Drag members: today's Morison strips of the design
(``timedomain.morison``), one member each; optional PTOs: dampers and today's end stops.
With ``fmu_interface`` the file is today's hydro FMU as a device FMU: the optimal damping at the
FMU's wave period (today's default), today's end stops and PI gains (``pto_mode`` 2), and an
``[fmu]`` table publishing today's variable names (``hydro_fmu.parameters``,
``hexsim_common.signals``; today's per-DOF ``drag_translation``, ``drag_rotation``,
``drag_flap`` each set the quadratic drag of their coordinates) and start values, with
``database_device = "platform"``: another design's database (FMU parameter ``database_file``)
regenerates the whole device from it, as today's hydro FMU follows a design. Today's exact
hydrostatics (its ``hydrostatics`` 1, 2): each body's hull mesh is its design's prisms
(``design.hydrostatics.HydrostaticModel``), weighed with the design's mass model, with
``hydrostatics_rest = "mesh"`` (``write_platform_device`` writes the meshes beside the file;
``platform_device`` holds them in memory).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hydro_fmu.database import BODIES, HydroDatabase
from hydro_fmu.device.file import WAVE_PERIOD, Device, device_from_dict

FREE_JOINT = "platform_motion"
HINGES = ("hinge1", "hinge2", "hinge3")
LOAD_POINT = "reference_point"  # where turbine and mooring loads enter (the origin)


def _vec(v) -> str:
    return "[" + ", ".join(repr(float(x)) for x in np.ravel(v)) + "]"


def _mat(m) -> str:
    return "[" + ", ".join(_vec(r) for r in np.asarray(m)) + "]"


def body_properties(m6: np.ndarray, ref: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, cog, inertia about the cog) of a 6x6 rigid-body mass matrix about ``ref``."""
    m = float(m6[0, 0])
    s = m6[3:6, 0:3] / m  # skew(cog - ref)
    d = np.array([s[2, 1], s[0, 2], s[1, 0]])
    inertia = m6[3:6, 3:6] - m * (d @ d * np.eye(3) - np.outer(d, d))
    return m, ref + d, 0.5 * (inertia + inertia.T)


def drag_members(db: HydroDatabase) -> list[list[str]]:
    """Per database body, the drag members of today's Morison model of the database's design
    (``timedomain.morison.drag_strips``: one member per strip, a cylinder pair for the column,
    the type's Cd of ``MEMBER_CD``) as TOML inline tables; empty lists without a design."""
    import tomllib

    from hydro_fmu.design.platform import design_from_dict
    from hydro_fmu.timedomain.morison import MEMBER_CD, drag_strips

    out: list[list[str]] = [[] for _ in BODIES]
    if not db.design_toml:
        return out
    s = drag_strips(design_from_dict(tomllib.loads(db.design_toml), "database design"), db.rho)
    rows = [[k, k + 1] for k in range(0, 2 * s.n_pairs, 2)]
    rows += [[k] for k in range(2 * s.n_pairs, s.n)]
    for r in rows:
        k = r[0]
        cd = MEMBER_CD[s.member[k]]
        dirs = "[" + ", ".join(_vec(s.direction[i]) for i in r) + "]"
        kind = "cylinder" if len(r) == 2 else "plane"
        out[int(s.body[k])].append(
            f'{{member = "{s.member[k]}", type = "{kind}", cd = {cd!r}, '
            f"area = {float(s.coeff[k] / (0.5 * db.rho * cd))!r}, point = {_vec(s.point[k])}, "
            f"directions = {dirs}, volume = {float(s.volume[k])!r}}}"
        )
    return out


def end_stop_settings(db: HydroDatabase) -> list[tuple[float, float]]:
    """(k_s, c_s) of each flap's end-stop buffer as today's hydro FMU sizes it
    (``pto.cushion_stiffness`` of ``pto.FLAP_BUFFER`` with the flap's (M + A_inf)_ii,
    c_s = b k_s); it engages at +-``FLAP_BUFFER.start`` with exponent ``FLAP_BUFFER.exponent``."""
    from hydro_fmu.timedomain.pto import FLAP_BUFFER, cushion_stiffness
    from hydro_fmu.timedomain.reduction import ReducedModel

    m = ReducedModel.from_database(db)
    inert = np.diag(m.mass + m.added_mass_inf)[6:9]
    k = [cushion_stiffness(float(i)) for i in inert]
    return [(float(k[i]), float(FLAP_BUFFER.damping_factor * k[i])) for i in range(3)]


def pi_gains(db: HydroDatabase) -> list[tuple[float, float, float]]:
    """(kp, ki, kd) of each flap's PI as today's hydro FMU makes them (``pto_mode`` 2:
    ``pto.design_pto`` with the flaps' hinge stiffness and (M + A_inf)_ii)."""
    from hydro_fmu.timedomain.pto import design_pto
    from hydro_fmu.timedomain.reduction import ReducedModel

    m = ReducedModel.from_database(db)
    k_hinge = np.maximum(np.diag(m.stiffness)[6:9], 1.0)
    inert = np.diag(m.mass + m.added_mass_inf)[6:9]
    p = design_pto(np.zeros(3), np.zeros(3), 2, np.zeros(3), False, k_hinge, inert)
    return [(float(p.kp[i]), float(p.ki[i]), float(p.kd[i])) for i in range(3)]


def design_statics(db: HydroDatabase) -> list[tuple[np.ndarray, float, np.ndarray]] | None:
    """Per database body, today's exact statics of the database's design
    (``design.hydrostatics.HydrostaticModel``): its prisms' triangles (T, 3, 3; global at rest),
    the mass and cog its mass model weighs it with; None without a design (cached per design:
    the arrays are shared, not to be changed)."""
    return _design_statics(db.design_toml) if db.design_toml else None


@functools.lru_cache(maxsize=4)
def _design_statics(design_toml: str) -> list[tuple[np.ndarray, float, np.ndarray]]:
    import tomllib

    from hydro_fmu.design.hydrostatics import HydrostaticModel
    from hydro_fmu.design.platform import design_from_dict

    m = HydrostaticModel(design_from_dict(tomllib.loads(design_toml), "database design"))
    mp = m.mass_props
    return [(t, float(mp.mass[b]), np.asarray(mp.cog[b], float)) for b, t in enumerate(m.tris)]


def todays_names() -> dict[str, str]:
    """Device variable -> today's hydro FMU name, of the platform's device FMU."""
    from hexsim_common.signals import ACCELERATION, POSE, VELOCITY
    from hydro_fmu.device.kinematics import FREE_DOFS
    from hydro_fmu.parameters import (
        FLAP_ANGLE,
        FLAP_RATE,
        FLAPS,
        PTO_POWER,
        PTO_TORQUE,
        STOP_TORQUE,
        HydroParameters,
    )

    out = {}
    for k, dof in enumerate(FREE_DOFS):
        out[f"{FREE_JOINT}_{dof}"] = POSE[k].name
        out[f"{FREE_JOINT}_{dof}_rate"] = VELOCITY[k].name
        out[f"{LOAD_POINT}_{ACCELERATION[k].name}"] = ACCELERATION[k].name
    for i, hinge in enumerate(HINGES):
        out |= {
            f"{hinge}_angle": FLAP_ANGLE[i].name,
            f"{hinge}_angle_rate": FLAP_RATE[i].name,
            f"{hinge}_force": PTO_TORQUE[i].name,
            f"{hinge}_power": PTO_POWER[i].name,
            f"{hinge}_stop_force": STOP_TORQUE[i].name,
        }
        for mine, today in (("damping", "pto_damping"), ("stiffness", "pto_stiffness"),
                            ("set_position", "pto_angle")):  # fmt: skip
            out[f"{hinge}_{mine}"] = f"{today}_{FLAPS[i]}"
        out[f"{hinge}_angle_quadratic_drag"] = "drag_flap"
    for k, dof in enumerate(FREE_DOFS):  # today's per-DOF quadratic drag, one value per group
        out[f"{FREE_JOINT}_{dof}_quadratic_drag"] = ("drag_translation", "drag_rotation")[k // 3]
    out["drag"] = "viscous_drag"
    fields = set(HydroParameters.__dataclass_fields__)
    missing = {v for k, v in out.items() if k.endswith(("_damping", "_stiffness", "_position",
               "_quadratic_drag")) or k == "drag"} - fields  # fmt: skip
    if missing:
        raise RuntimeError(f"not hydro parameters: {sorted(missing)}")
    return out


def _fmu_table() -> list[str]:
    from hexsim_common.signals import AERO_LOAD, LOAD, MOOR_LOAD
    from hydro_fmu.parameters import HydroParameters

    def prefix(group) -> str:
        return group[0].name.removesuffix("_" + LOAD[0].name)

    step = HydroParameters().internal_step
    lines = ["", "[fmu]", 'jonswap_band = "peak"', 'database_device = "platform"',
             'convolution_kernel = "matched"',
             f'accelerations = ["{LOAD_POINT}"]',
             f"parameters = {{ internal_step = {step!r} }}", "", "[fmu.names]"]  # fmt: skip
    lines += [f'{k} = "{v}"' for k, v in todays_names().items()]
    for group in (AERO_LOAD, MOOR_LOAD):
        lines += ["", "[[fmu.load_inputs]]", f'point = "{LOAD_POINT}"',
                  f'prefix = "{prefix(group)}"']  # fmt: skip
    return lines


def platform_device_toml(
    db: HydroDatabase,
    database_file: str | Path,
    pto_damping: Sequence[float] | None = None,
    end_stops: bool = False,
    held: tuple[str, Sequence[float], Sequence[Sequence[float]] | None] | None = None,
    fmu_interface: bool = False,
    meshes: Sequence[str] | None = None,
) -> str:
    """The device file (TOML text) of the platform whose hydro database is ``db``
    (stored at ``database_file``, our BEMIO h5), with the Morison drag members of its design;
    ``pto_damping`` [N m s/rad] per flap adds a damper PTO on each hinge, ``end_stops`` today's
    end-stop buffers on it (engaging at +-50 deg), ``held`` = (held_by, angles [rad], gains
    (kp, ki, kd) per flap or None) holds the flaps (today's pto_mode 1: ``constraint``,
    2: ``pi``); ``fmu_interface``: today's hydro FMU (its damping rule, end stops, PI gains,
    names: the module's docstring; ``pto_damping`` None); ``meshes``: per body the STL file
    of its design's prisms (``write_platform_device``): today's exact hydrostatics."""
    from hydro_fmu.timedomain.pto import FLAP_BUFFER

    if fmu_interface:
        end_stops, gains = True, pi_gains(db)
    drag = drag_members(db)
    stops = end_stop_settings(db) if end_stops else None
    statics = design_statics(db) if meshes is not None else None
    lines = [
        "# Generated from the design's hydro database (hydro_fmu.device.platform).",
        'name = "platform"',
        'description = "hexagonal platform with three hinged flaps"',
        *(['hydrostatics_rest = "mesh"'] if meshes is not None else []),
        "",
        "[database]",
        f'file = "{Path(database_file).as_posix()}"',
        'format = "bemio"',
    ]
    for b, name in enumerate(BODIES):
        m, cog, inertia = body_properties(db.mass_matrices[b], db.reference_points[b])
        lines += [
            "",
            "[[bodies]]",
            f'name = "{name}"',
            f'database_body = "{name}"',
            f"mass = {m!r}",
            f"inertia = {_mat(inertia)}",
            f"cog = {_vec(cog)}",
            f"reference_point = {_vec(db.reference_points[b])}",
        ]
        if statics is not None:
            lines += [f'hydrostatics_mesh = "{Path(meshes[b]).as_posix()}"',
                      f"hydrostatics_mass = {statics[b][1]!r}",
                      f"hydrostatics_cog = {_vec(statics[b][2])}"]  # fmt: skip
        if drag[b]:
            lines += ["drag = ["] + [f"  {m}," for m in drag[b]] + ["]"]
    lines += [
        "",
        "[[joints]]",
        f'name = "{FREE_JOINT}"',
        'type = "free"',
        'parent = "ground"',
        'child = "platform"',
        f"point = {_vec(db.reference_points[0])}",
    ]
    for i, hinge in enumerate(HINGES):
        lines += [
            "",
            "[[joints]]",
            f'name = "{hinge}"',
            'type = "revolute"',
            'parent = "platform"',
            f'child = "{BODIES[i + 1]}"',
            f"point = {_vec(db.reference_points[i + 1])}",
            f"axis = {_vec(db.hinge_axes[i])}",
        ]
        if pto_damping is not None or stops is not None or held is not None or fmu_interface:
            lines += ["", "[joints.pto]"]
        if fmu_interface and pto_damping is None:
            lines += ['damping = "optimal"', f'optimal_period = "{WAVE_PERIOD}"']
        if fmu_interface and held is None:
            lines += [f"held_gains = {_vec(gains[i])}"]
        if held is not None:
            by, angles, gains = held
            lines += ["held = true", f'held_by = "{by}"', f"held_position = {float(angles[i])!r}"]
            if gains is not None:
                lines += [f"held_gains = {_vec(gains[i])}"]
        if pto_damping is not None:
            lines += [f"damping = {float(pto_damping[i])!r}"]
        if stops is not None:
            lines += [
                f"end_stops = [{float(-FLAP_BUFFER.start)!r}, {float(FLAP_BUFFER.start)!r}]",
                f"end_stop_stiffness = {stops[i][0]!r}",
                f"end_stop_damping = {stops[i][1]!r}",
                f"end_stop_exponent = {float(FLAP_BUFFER.exponent)!r}",
            ]
    lines += [
        "",
        "[[load_points]]",
        f'name = "{LOAD_POINT}"',
        'body = "platform"',
        f"point = {_vec(db.reference_points[0])}",
    ]
    if fmu_interface:
        lines += _fmu_table()
    return "\n".join(lines + [""])


def platform_device(
    db: HydroDatabase,
    database_file: str | Path,
    pto_damping: Sequence[float] | None = None,
    end_stops: bool = False,
    held: tuple[str, Sequence[float], Sequence[Sequence[float]] | None] | None = None,
    fmu_interface: bool = False,
    hulls: bool = False,
) -> Device:
    """The platform's Device (parsed from its generated TOML; see ``platform_device_toml``);
    with ``hulls`` its design's prisms as the bodies' hulls in memory, weighed as today's
    statics, ``hydrostatics_rest = "mesh"`` (today's exact hydrostatics)."""
    import tomllib

    path = Path(database_file)
    text = platform_device_toml(db, path.name, pto_damping, end_stops, held, fmu_interface)
    dev = device_from_dict(tomllib.loads(text), path.parent, source="generated platform device")
    statics = design_statics(db) if hulls else None
    if statics is not None:
        dev.hydrostatics_rest = "mesh"
        for body, (tris, mass, cog) in zip(dev.bodies, statics, strict=True):
            body.hull, body.hydrostatics_mass, body.hydrostatics_cog = tris - body.cog, mass, cog
    return dev


def write_platform_device(db: HydroDatabase, database_file: str | Path, out: str | Path) -> Path:
    """Write today's hydro FMU as a device file ``out`` (``platform_device_toml`` with
    ``fmu_interface``; ``database_file`` as the file names it) and, beside it, each body's hull
    mesh ``<out stem>_<body>.stl`` (its design's prisms, in the body's frame: today's exact
    hydrostatics) when the database has a design."""
    from hydro_fmu.device.bem import write_ascii_stl

    out = Path(out)
    statics, meshes = design_statics(db), None
    if statics is not None:
        meshes = [f"{out.stem}_{name}.stl" for name in BODIES]
        for b, (tris, _, _) in enumerate(statics):
            cog = body_properties(db.mass_matrices[b], db.reference_points[b])[1]
            write_ascii_stl(out.parent / meshes[b], tris - cog, BODIES[b])
    out.write_text(platform_device_toml(db, database_file, fmu_interface=True, meshes=meshes))
    return out
