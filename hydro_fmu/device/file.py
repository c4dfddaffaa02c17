"""Device description file (TOML): bodies, joints, PTOs and load points over a hydro database.

A device is a tree of rigid bodies joined to the ground or to each other; its generalized
coordinates follow from the joints (``hydro_fmu.device.kinematics``). Keys (docs/devices.md has
the same list with examples); paths are relative to the device file:

``name``            device name (identifier: letters, digits, ``_``), used in FMU variable names
``description``     optional free text
``[database]``
  ``file``          BEMIO HDF5 (``.h5``), capytaine netCDF (``.nc``) or WAMIT output (``.out``)
  ``format``        optional: ``bemio``, ``capytaine`` or ``wamit`` (default from the suffix)
  ``rho``           water density [kg/m^3] (WAMIT files do not state it; default 1000)
``[[bodies]]``      one table per body
  ``name``          identifier, unique
  ``database_body`` which database body it is: 1-based index or the database's body name
  ``mass``          kg, or ``"equilibrium"`` = the displaced water mass rho V of that body
  ``inertia``       [Ixx, Iyy, Izz] or a 3x3 tensor [kg m^2] about the centre of gravity
  ``cog``           centre of gravity at rest [m], global
  ``reference_point`` optional: the point the database's coefficients of this body are about;
                    needed for a capytaine netCDF (which does not store it), checked otherwise
  ``[[bodies.drag]]`` optional Morison drag members: ``point`` [m] global at rest, ``area``
                    [m^2], ``cd``, ``directions`` (unit vectors; default the three global axes),
                    ``type`` ``plane`` (default: each direction alone) or ``cylinder`` (two
                    directions normal to its axis sharing |s_perp|), ``member`` (a label),
                    ``volume`` [m^3] (default 0: the FMU's inertia correction ``drag_ca``)
  ``hydrostatics_mesh`` optional hull mesh (STL) for nonlinear hydrostatics, in the body's own
                    frame (origin at its cog at rest, as WEC-Sim's), outward normals
  ``hydrostatics_mass``, ``hydrostatics_cog`` optional: the weight [kg] and its point at rest
                    [m, global] the nonlinear hydrostatics apply (default ``mass``, ``cog``; our
                    platform: its design's mass model, as today's statics)
``[[joints]]``      one per body (the body is the joint's ``child``)
  ``name``          identifier, unique; names the joint's coordinates (``<name>_<dof>``)
  ``type``          ``fixed``, ``free`` (6 DOF), ``planar`` (surge, heave, pitch in the x-z
                    plane: WEC-Sim's "floating 3DOF"), ``revolute`` (hinge), ``prismatic``
  ``parent``        ``"ground"`` or a body name; ``child``: a body name
  ``point``         [m] global at rest: the joint's point (free/planar: the point whose
                    translation the coordinates are; revolute: on the axis); default the child's
                    reference point for fixed/free/planar, required for revolute/prismatic
  ``axis``          revolute/prismatic: direction (normalised)
  ``[joints.pto]``  revolute/prismatic only: ``damping`` [N s/m or N m s/rad] or
                    ``"optimal"`` (single-DOF optimum at ``optimal_period`` [s], or
                    ``"wave_period"``: the FMU's wave period, none without one), ``stiffness``
                    (default 0), ``held`` (lock at ``held_position``, default 0; ``held_by``
                    ``constraint`` (default: coordinate removed) or ``pi`` with ``held_gains``
                    [kp, ki, kd]: -kp e - ki int e - kd de/dt, e = q - held_position), ``end_stops``
                    [lower, upper] where the stops' buffers engage, with ``end_stop_stiffness``
                    k_s, ``end_stop_damping`` c_s (default 0), ``end_stop_exponent`` n (>= 1,
                    default 1): d^n (k_s + c_s d') past a stop, never pulling (the flaps' law,
                    ``timedomain.pto.buffer_push``)
``hydrostatics_rest`` optional: the nonlinear hydrostatics at rest: ``"database"`` (default:
                    the database's Q0 plus the meshes' change from rest) or ``"mesh"`` (the meshes'
                    own force throughout, as today's platform FMU)
``[[load_points]]`` named points where other FMUs' loads enter and whose motion is published:
  ``name``, ``body``, ``point`` [m] global at rest
``[fmu]``           optional: the FMU's interface (published names, load sources, start
                    values; ``hydro_fmu.device.interface``)

Every problem of a file is collected and reported at once (``HexsimInputErrors``).
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hydro_fmu.device.interface import FmuInterface, parse_interface

Array = NDArray[np.float64]
JOINT_TYPES = ("fixed", "free", "planar", "revolute", "prismatic")
FORMATS = {".h5": "bemio", ".hdf5": "bemio", ".nc": "capytaine", ".out": "wamit", ".gz": "wamit"}
GROUND = "ground"
NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
DEVICES_DIR = Path(__file__).resolve().parent.parent / "data" / "devices"


DRAG_TYPES = ("plane", "cylinder")
WAVE_PERIOD = "wave_period"  # optimal_period: the FMU's wave period


@dataclass
class DragMember:
    point: Array
    area: float
    cd: float
    directions: Array  # (k, 3) unit vectors
    type: str = "plane"  # "plane": each direction alone; "cylinder": two sharing |s_perp|
    member: str = ""  # what it is (e.g. column, pontoon, spoke, flap: morison.MEMBER_CD)
    volume: float = 0.0  # [m^3] for the FMU's Morison inertia correction (drag_ca)


@dataclass
class Body:
    name: str
    database_body: int | str | None
    mass: float | str  # kg or "equilibrium" (resolved against the database)
    inertia: Array  # (3, 3) about the cog
    cog: Array
    reference_point: Array | None = None
    drag: list[DragMember] = field(default_factory=list)
    hydrostatics_mesh: Path | None = None
    hydrostatics_mass: float | None = None  # the nonlinear statics' weight (default mass)
    hydrostatics_cog: Array | None = None  # and its point (default cog)
    hull: Array | None = None  # (T, 3, 3) mesh triangles given in memory (as the mesh's frame)


REST_BALANCES = ("database", "mesh")  # hydrostatics_rest


@dataclass
class PTO:
    damping: float | str = 0.0  # or "optimal"
    optimal_period: float | str | None = None  # [s] or "wave_period" (the FMU's)
    stiffness: float = 0.0
    held: bool = False
    held_position: float = 0.0
    held_by: str = "constraint"  # or "pi": a PI(D) torque/force holds it (coordinate kept)
    held_gains: tuple[float, float, float] | None = None  # (kp, ki, kd) of "pi"
    end_stops: tuple[float, float] | None = None
    end_stop_stiffness: float = 0.0
    end_stop_damping: float = 0.0  # c_s of the buffer d^n (k_s + c_s d')
    end_stop_exponent: float = 1.0  # n >= 1 (1 with c_s = 0: a linear spring)

    @property
    def locked(self) -> bool:
        """Held as a kinematic constraint (its coordinate removed)?"""
        return self.held and self.held_by == "constraint"

    @property
    def pi(self) -> bool:
        """Held at ``held_position`` by a PI(D) (its coordinate kept; damping, stiffness unused)?"""
        return self.held and self.held_by == "pi"


@dataclass
class Joint:
    name: str
    type: str
    parent: str
    child: str
    point: Array | None
    axis: Array | None = None
    pto: PTO | None = None


@dataclass
class LoadPoint:
    name: str
    body: str
    point: Array


@dataclass
class Device:
    name: str
    database_file: Path
    database_format: str
    bodies: list[Body]
    joints: list[Joint]
    load_points: list[LoadPoint] = field(default_factory=list)
    rho: float = 1000.0
    description: str = ""
    source: str = ""
    fmu: FmuInterface = field(default_factory=FmuInterface)
    hydrostatics_rest: str = "database"  # or "mesh" (REST_BALANCES)

    def body(self, name: str) -> Body:
        return next(b for b in self.bodies if b.name == name)

    def body_index(self, name: str) -> int:
        return [b.name for b in self.bodies].index(name)


class _Collector:
    """Gathers problems as (field, message) so a file is reported once, completely."""

    def __init__(self) -> None:
        self.errors: list[HexsimInputError] = []

    def add(self, where: str, problem: str) -> None:
        self.errors.append(HexsimInputError(where, problem))

    def number(self, where: str, value, *, positive=False, nonneg=False) -> float | None:
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.add(where, f"must be a number, got {value!r}")
            return None
        x = float(value)
        if not np.isfinite(x):
            self.add(where, f"must be finite, got {x}")
            return None
        if positive and x <= 0:
            self.add(where, f"must be > 0, got {x}")
            return None
        if nonneg and x < 0:
            self.add(where, f"must be >= 0, got {x}")
            return None
        return x

    def vector(self, where: str, value, n: int = 3) -> Array | None:
        if not isinstance(value, list) or len(value) != n:
            self.add(where, f"must be a list of {n} numbers, got {value!r}")
            return None
        out = [self.number(f"{where}[{i}]", v) for i, v in enumerate(value)]
        return None if any(v is None for v in out) else np.array(out, dtype=float)

    def name(self, where: str, value) -> str | None:
        if not isinstance(value, str) or not NAME_RE.match(value):
            self.add(where, f"must be an identifier (letters, digits, _), got {value!r}")
            return None
        return value


def _known_keys(c: _Collector, where: str, table: dict, keys: set[str]) -> None:
    for k in table:
        if k not in keys:
            c.add(f"{where}.{k}", f"unknown key (known: {', '.join(sorted(keys))})")


def _inertia(c: _Collector, where: str, value) -> Array | None:
    if isinstance(value, list) and len(value) == 3 and all(isinstance(v, list) for v in value):
        rows = [c.vector(f"{where}[{i}]", v) for i, v in enumerate(value)]
        if any(r is None for r in rows):
            return None
        m = np.array(rows)
        if not np.allclose(m, m.T, rtol=1e-9, atol=1e-9 * np.abs(m).max()):
            c.add(where, "3x3 inertia tensor must be symmetric")
            return None
    else:
        d = c.vector(where, value)
        if d is None:
            return None
        m = np.diag(d)
    if np.any(np.linalg.eigvalsh(m) < 0):
        c.add(where, "inertia must be positive semi-definite")
        return None
    return m


def _parse_pto(c: _Collector, where: str, t) -> PTO | None:
    if not isinstance(t, dict):
        c.add(where, "must be a table")
        return None
    keys = {
        "damping",
        "optimal_period",
        "stiffness",
        "held",
        "held_position",
        "held_by",
        "held_gains",
        "end_stops",
        "end_stop_stiffness",
        "end_stop_damping",
        "end_stop_exponent",
    }
    _known_keys(c, where, t, keys)
    p = PTO()
    d = t.get("damping", 0.0)
    if d == "optimal":
        p.damping = "optimal"
        if "optimal_period" not in t:
            c.add(f"{where}.optimal_period", 'needed with damping = "optimal"')
        elif t["optimal_period"] == WAVE_PERIOD:
            p.optimal_period = WAVE_PERIOD
        else:
            p.optimal_period = c.number(
                f"{where}.optimal_period", t["optimal_period"], positive=True
            )
    else:
        v = c.number(f"{where}.damping", d, nonneg=True)
        p.damping = 0.0 if v is None else v
    p.stiffness = c.number(f"{where}.stiffness", t.get("stiffness", 0.0)) or 0.0
    held = t.get("held", False)
    if not isinstance(held, bool):
        c.add(f"{where}.held", f"must be true or false, got {held!r}")
    p.held = bool(held)
    p.held_position = c.number(f"{where}.held_position", t.get("held_position", 0.0)) or 0.0
    p.held_by = t.get("held_by", "constraint")
    if p.held_by not in ("constraint", "pi"):
        c.add(f"{where}.held_by", f"must be constraint or pi, got {p.held_by!r}")
    if "held_gains" in t:
        g = c.vector(f"{where}.held_gains", t["held_gains"])
        if g is not None and np.any(g < 0):
            c.add(f"{where}.held_gains", f"kp, ki, kd must be >= 0, got {g.tolist()}")
        elif g is not None:
            p.held_gains = (float(g[0]), float(g[1]), float(g[2]))
    if p.held_by == "pi" and p.held_gains is None and "held_gains" not in t:
        c.add(f"{where}.held_gains", 'needed with held_by = "pi": [kp, ki, kd]')
    if p.held_by == "pi" and not p.held:
        c.add(f"{where}.held_by", "pi needs held = true")
    if "end_stops" in t:
        s = c.vector(f"{where}.end_stops", t["end_stops"], 2)
        if s is not None:
            if s[0] >= s[1]:
                c.add(f"{where}.end_stops", f"lower {s[0]} must be below upper {s[1]}")
            p.end_stops = (float(s[0]), float(s[1]))
    p.end_stop_stiffness = (
        c.number(f"{where}.end_stop_stiffness", t.get("end_stop_stiffness", 0.0), nonneg=True)
        or 0.0
    )
    p.end_stop_damping = (
        c.number(f"{where}.end_stop_damping", t.get("end_stop_damping", 0.0), nonneg=True) or 0.0
    )
    n = c.number(f"{where}.end_stop_exponent", t.get("end_stop_exponent", 1.0))
    if n is not None and n < 1.0:
        c.add(f"{where}.end_stop_exponent", f"must be >= 1, got {n}")
    elif n is not None:
        p.end_stop_exponent = n
    if p.end_stops is not None and p.end_stop_stiffness == 0.0:
        c.add(f"{where}.end_stop_stiffness", "must be > 0 when end_stops are given")
    return p


def _parse_body(c: _Collector, where: str, t, base: Path) -> Body | None:
    if not isinstance(t, dict):
        c.add(where, "must be a table")
        return None
    keys = {
        "name",
        "database_body",
        "mass",
        "inertia",
        "cog",
        "reference_point",
        "drag",
        "hydrostatics_mesh",
        "hydrostatics_mass",
        "hydrostatics_cog",
    }
    _known_keys(c, where, t, keys)
    name = c.name(f"{where}.name", t.get("name"))
    where = f"body {name}" if name else where
    for k in ("mass", "inertia", "cog"):
        if k not in t:
            c.add(f"{where}.{k}", "missing")
    mass = t.get("mass")
    if mass != "equilibrium" and mass is not None:
        mass = c.number(f"{where}.mass", mass, positive=True)
    inertia = _inertia(c, f"{where}.inertia", t["inertia"]) if "inertia" in t else None
    cog = c.vector(f"{where}.cog", t["cog"]) if "cog" in t else None
    ref = (
        c.vector(f"{where}.reference_point", t["reference_point"])
        if "reference_point" in t
        else None
    )
    dbb = t.get("database_body")
    if dbb is not None and not (isinstance(dbb, str) or (isinstance(dbb, int) and dbb >= 1)):
        c.add(f"{where}.database_body", f"must be a 1-based index or a name, got {dbb!r}")
    drag = []
    for i, m in enumerate(t.get("drag", [])):
        w = f"{where}.drag[{i}]"
        if not isinstance(m, dict):
            c.add(w, "must be a table")
            continue
        _known_keys(c, w, m, {"point", "area", "cd", "directions", "type", "member", "volume"})
        p = c.vector(f"{w}.point", m.get("point"))
        a = c.number(f"{w}.area", m.get("area"), positive=True)
        cd = c.number(f"{w}.cd", m.get("cd"), nonneg=True)
        vol = c.number(f"{w}.volume", m.get("volume", 0.0), nonneg=True)
        kind = m.get("type", "plane")
        if kind not in DRAG_TYPES:
            c.add(f"{w}.type", f"must be one of {', '.join(DRAG_TYPES)}, got {kind!r}")
        label = m.get("member", "")
        if not isinstance(label, str):
            c.add(f"{w}.member", f"must be a text, got {label!r}")
        dirs = np.eye(3)
        if "directions" in m:
            raw = m["directions"] if isinstance(m["directions"], list) else [None]
            vs = [c.vector(f"{w}.directions[{k}]", d) for k, d in enumerate(raw)]
            if all(v is not None and np.linalg.norm(v) > 0 for v in vs) and vs:
                dirs = np.array([v / np.linalg.norm(v) for v in vs])
            else:
                c.add(f"{w}.directions", "must be a non-empty list of non-zero vectors")
        elif kind == "cylinder":
            c.add(f"{w}.directions", "a cylinder needs its two directions normal to its axis")
        if kind == "cylinder" and "directions" in m:
            if len(dirs) != 2 or abs(float(dirs[0] @ dirs[1])) > 1e-9:
                c.add(f"{w}.directions", "a cylinder needs exactly two perpendicular directions")
        if p is not None and a is not None and cd is not None and kind in DRAG_TYPES:
            drag.append(DragMember(p, a, cd, dirs, kind, str(label), vol or 0.0))
    mesh = None
    if "hydrostatics_mesh" in t:
        mesh = base / str(t["hydrostatics_mesh"])
        if not mesh.exists():
            c.add(f"{where}.hydrostatics_mesh", f"{mesh} does not exist")
    hs_mass = hs_cog = None
    if "hydrostatics_mass" in t:
        hs_mass = c.number(f"{where}.hydrostatics_mass", t["hydrostatics_mass"], positive=True)
    if "hydrostatics_cog" in t:
        hs_cog = c.vector(f"{where}.hydrostatics_cog", t["hydrostatics_cog"])
    if name is None or mass is None or inertia is None or cog is None:
        return None
    return Body(name, dbb, mass, inertia, cog, ref, drag, mesh, hs_mass, hs_cog)


def _parse_joint(c: _Collector, where: str, t) -> Joint | None:
    if not isinstance(t, dict):
        c.add(where, "must be a table")
        return None
    _known_keys(c, where, t, {"name", "type", "parent", "child", "point", "axis", "pto"})
    name = c.name(f"{where}.name", t.get("name"))
    where = f"joint {name}" if name else where
    jt = t.get("type")
    if jt not in JOINT_TYPES:
        c.add(f"{where}.type", f"must be one of {', '.join(JOINT_TYPES)}, got {jt!r}")
        jt = None
    parent = c.name(f"{where}.parent", t.get("parent"))
    child = c.name(f"{where}.child", t.get("child"))
    point = c.vector(f"{where}.point", t["point"]) if "point" in t else None
    axis = None
    if jt in ("revolute", "prismatic"):
        if point is None and "point" not in t:
            c.add(f"{where}.point", f"needed for a {jt} joint")
        if "axis" not in t:
            c.add(f"{where}.axis", f"needed for a {jt} joint")
        else:
            axis = c.vector(f"{where}.axis", t["axis"])
            if axis is not None:
                n = np.linalg.norm(axis)
                if n == 0:
                    c.add(f"{where}.axis", "must not be zero")
                    axis = None
                else:
                    axis = axis / n
    elif "axis" in t:
        c.add(f"{where}.axis", f"not used by a {jt} joint")
    pto = None
    if "pto" in t:
        if jt not in ("revolute", "prismatic"):
            c.add(f"{where}.pto", f"a PTO needs a revolute or prismatic joint, not {jt}")
        else:
            pto = _parse_pto(c, f"{where}.pto", t["pto"])
    if None in (name, jt, parent, child):
        return None
    return Joint(name, jt, parent, child, point, axis, pto)


def _check_tree(c: _Collector, bodies: list[Body], joints: list[Joint]) -> None:
    names = [b.name for b in bodies]
    for n in {n for n in names if names.count(n) > 1}:
        c.add(f"body {n}", "name used twice")
    jn = [j.name for j in joints]
    for n in {n for n in jn if jn.count(n) > 1}:
        c.add(f"joint {n}", "name used twice")
    for n in set(names) & set(jn):
        c.add(f"joint {n}", "a joint and a body share this name")
    child_of: dict[str, Joint] = {}
    for j in joints:
        if j.child not in names:
            c.add(f"joint {j.name}.child", f"{j.child!r} is not a body")
        elif j.child in child_of:
            other = child_of[j.child].name
            c.add(f"joint {j.name}.child", f"body {j.child} already joined by {other}")
        else:
            child_of[j.child] = j
        if j.parent != GROUND and j.parent not in names:
            c.add(f"joint {j.name}.parent", f"{j.parent!r} is neither 'ground' nor a body")
        if j.parent == j.child:
            c.add(f"joint {j.name}", "joins a body to itself")
    for b in names:
        if b not in child_of:
            c.add(f"body {b}", "no joint has it as child (every body needs one joint)")
    for b in names:  # every chain must end at the ground
        seen, cur = [], b
        while cur in child_of and cur not in seen:
            seen.append(cur)
            cur = child_of[cur].parent
        if cur != GROUND and cur in seen:
            c.add(f"body {b}", f"joint loop through {' -> '.join(seen)}")


def device_from_dict(data: dict, base: Path, source: str = "") -> Device:
    """Build and check a Device from parsed TOML; raises HexsimInputErrors listing all problems."""
    c = _Collector()
    top = {"name", "description", "database", "bodies", "joints", "load_points", "fmu",
           "hydrostatics_rest"}  # fmt: skip
    _known_keys(c, "device", data, top)
    name = c.name("name", data.get("name"))
    rest = data.get("hydrostatics_rest", "database")
    if rest not in REST_BALANCES:
        c.add("hydrostatics_rest", f"must be one of {', '.join(REST_BALANCES)}, got {rest!r}")
    db = data.get("database")
    db_file, fmt, rho = None, None, 1000.0
    if not isinstance(db, dict) or "file" not in db:
        c.add("database.file", "missing")
    else:
        _known_keys(c, "database", db, {"file", "format", "rho"})
        db_file = base / str(db["file"])
        if not db_file.exists():
            c.add("database.file", f"{db_file} does not exist")
        fmt = db.get("format", FORMATS.get(db_file.suffix.lower()))
        if fmt not in ("bemio", "capytaine", "wamit"):
            c.add("database.format", f"must be bemio, capytaine or wamit, got {fmt!r}")
        if "rho" in db:
            rho = c.number("database.rho", db["rho"], positive=True) or rho
    raw_bodies = data.get("bodies", [])
    raw_joints = data.get("joints", [])
    if not raw_bodies:
        c.add("bodies", "at least one [[bodies]] table is needed")
    bodies = [b for i, t in enumerate(raw_bodies) if (b := _parse_body(c, f"bodies[{i}]", t, base))]
    joints = [j for i, t in enumerate(raw_joints) if (j := _parse_joint(c, f"joints[{i}]", t))]
    if len(bodies) == len(raw_bodies) and len(joints) == len(raw_joints):
        _check_tree(c, bodies, joints)
    loads = []
    bnames = {b.name for b in bodies}
    for i, t in enumerate(data.get("load_points", [])):
        w = f"load_points[{i}]"
        if not isinstance(t, dict):
            c.add(w, "must be a table")
            continue
        _known_keys(c, w, t, {"name", "body", "point"})
        n = c.name(f"{w}.name", t.get("name"))
        b = t.get("body")
        if b not in bnames:
            c.add(f"{w}.body", f"{b!r} is not a body")
        p = c.vector(f"{w}.point", t.get("point"))
        if n and b in bnames and p is not None:
            loads.append(LoadPoint(n, b, p))
    ln = [lp.name for lp in loads]
    for n in {n for n in ln if ln.count(n) > 1}:
        c.add(f"load point {n}", "name used twice")
    for n in set(ln) & (bnames | {j.name for j in joints}):
        c.add(f"load point {n}", "a body or joint has this name (their FMU variables would clash)")
    fmu = parse_interface(c, data.get("fmu"), set(ln))
    if c.errors:
        raise HexsimInputErrors(c.errors, context=f"device file {source or base}")
    return Device(
        name=name,
        database_file=db_file,
        database_format=fmt,
        bodies=bodies,
        joints=joints,
        load_points=loads,
        rho=rho,
        description=str(data.get("description", "")),
        source=source,
        fmu=fmu,
        hydrostatics_rest=rest,
    )


def load_device(path: str | Path) -> Device:
    """Read and check a device file; a bare name (``rm3``, ``oswec``) is a shipped device."""
    p = Path(path)
    if not p.exists() and not p.suffix and (DEVICES_DIR / str(path) / f"{path}.toml").exists():
        p = DEVICES_DIR / str(path) / f"{path}.toml"
    if not p.exists():
        shipped = ", ".join(sorted(d.name for d in DEVICES_DIR.iterdir() if d.is_dir()))
        raise HexsimInputError("device file", f"{path} does not exist (shipped: {shipped})")
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as e:
        raise HexsimInputError(f"device file {p}", f"not valid TOML: {e}") from e
    return device_from_dict(data, p.parent, source=str(p))
