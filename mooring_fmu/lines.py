"""The catenary line systems (MoorPy): the OC4 DeepCwind mooring on the OC4 semi and on the hexagon.

Three homogeneous chains at azimuths 60°, 180°, 300° (data in ``data/mooring_lines.toml``).

Fairleads on the hexagon (the paper does not give them; our choice): the three line azimuths are
the outward normals of the hexagon sides 60°, 180°, 300° (vertices at 30°, 90°, ...), so each
fairlead sits at the midpoint of that side, on the outer face of the pontoon at mid-height:
radius = apothem + w_xy/2 = l_s·√3/2 + w_xy/2 = 25.88 m, z = z_dr + w_z/2 = −19.5 m. This keeps the
system three-fold symmetric with radial lines, puts the fairlead on the platform's outer edge, and
keeps the chain clear of the flap standing on the same side (the chain leaves outward and down
from below the pontoon top, the flap is above it).

Calibration: the chain diameter is scaled by s, with the mass per length and EA scaled by s² (as
for a chain whose properties go with d², e.g. MoorPy's chain property formulas). Because weight,
buoyancy and EA all scale with s², the catenary shape is unchanged and every tension scales
exactly by s²; :func:`calibrate_diameter_scale` still solves for s numerically.

Loads are returned as MoorPy gives them for a coupled body: forces and moments on the platform in
the global frame, about the platform reference point at its current position. MoorPy's body
rotation matrix is Rz(yaw)·Ry(pitch)·Rx(roll), the same as ``hexsim_common.frames``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexsim_common.errors import HexsimInputError, check_finite_array, check_positive

DATA = Path(__file__).resolve().parent / "data"
LINES_FILE = DATA / "mooring_lines.toml"


@lru_cache(maxsize=1)
def line_data() -> dict:
    """The line, site and platform data of ``data/mooring_lines.toml``."""
    with open(LINES_FILE, "rb") as f:
        return tomllib.load(f)


@dataclass(frozen=True)
class LineSystemSpec:
    """Everything that defines a three-line catenary system (SI units, angles in degrees)."""

    name: str
    fairlead_radius: float
    fairlead_z: float
    water_depth: float = 200.0
    anchor_radius: float = 837.6
    length: float = 835.35
    diameter: float = 0.0766
    mass_per_length: float = 113.35
    axial_stiffness: float = 753.6e6
    seabed_friction: float = 1.0
    azimuths_deg: tuple[float, ...] = (60.0, 180.0, 300.0)
    diameter_scale: float = 1.0

    def __post_init__(self) -> None:
        for field in (
            "fairlead_radius",
            "water_depth",
            "anchor_radius",
            "length",
            "diameter",
            "mass_per_length",
            "axial_stiffness",
            "diameter_scale",
        ):
            check_positive(field, getattr(self, field))
        if not -self.water_depth < self.fairlead_z < 0:
            raise HexsimInputError(
                "fairlead_z", f"must be between the seabed and the SWL, got {self.fairlead_z}"
            )

    # -- scaled line properties -----------------------------------------------------------------
    @property
    def scaled_diameter(self) -> float:
        return self.diameter * self.diameter_scale

    @property
    def scaled_mass_per_length(self) -> float:
        return self.mass_per_length * self.diameter_scale**2

    @property
    def scaled_axial_stiffness(self) -> float:
        return self.axial_stiffness * self.diameter_scale**2

    def with_scale(self, s: float) -> LineSystemSpec:
        """The same system with diameter scale factor ``s``."""
        return replace(self, diameter_scale=float(s))

    # -- geometry ---------------------------------------------------------------------------------
    def fairleads(self) -> NDArray[np.float64]:
        """Fairlead positions in the platform frame, one row per line [m]."""
        a = np.deg2rad(self.azimuths_deg)
        r = self.fairlead_radius
        return np.column_stack([r * np.cos(a), r * np.sin(a), np.full(a.size, self.fairlead_z)])

    def anchors(self) -> NDArray[np.float64]:
        """Anchor positions in the global frame, one row per line [m]."""
        a = np.deg2rad(self.azimuths_deg)
        r = self.anchor_radius
        return np.column_stack([r * np.cos(a), r * np.sin(a), np.full(a.size, -self.water_depth)])

    def describe(self) -> dict:
        """A flat description (for HDF5 attributes and reports)."""
        d = asdict(self)
        d["azimuths_deg"] = list(self.azimuths_deg)
        d["scaled_diameter"] = self.scaled_diameter
        d["scaled_mass_per_length"] = self.scaled_mass_per_length
        d["scaled_axial_stiffness"] = self.scaled_axial_stiffness
        return d


def _common_kwargs() -> dict:
    d = line_data()
    ln, site = d["line"], d["site"]
    return dict(
        water_depth=site["water_depth_m"],
        anchor_radius=site["anchor_radius_m"],
        length=ln["unstretched_length_m"],
        diameter=ln["diameter_m"],
        mass_per_length=ln["mass_per_length_kg_m"],
        axial_stiffness=ln["axial_stiffness_N"],
        seabed_friction=ln["seabed_friction"],
        azimuths_deg=tuple(ln["azimuths_deg"]),
    )


def oc4_semi_spec() -> LineSystemSpec:
    """The original OC4 DeepCwind mooring on the OC4 semi's fairleads (r = 40.868 m, z = −14 m)."""
    oc4 = line_data()["oc4_semi"]
    return LineSystemSpec(
        name="OC4 DeepCwind semi",
        fairlead_radius=oc4["fairlead_radius_m"],
        fairlead_z=oc4["fairlead_z_m"],
        **_common_kwargs(),
    )


def hexagon_fairlead(
    side_length: float, pontoon_width: float, pontoon_height: float, draft: float
) -> tuple[float, float]:
    """(radius, z) of a fairlead at a side midpoint, outer pontoon face, pontoon mid-height."""
    check_positive("side_length", side_length)
    check_positive("pontoon_width", pontoon_width)
    check_positive("pontoon_height", pontoon_height)
    apothem = side_length * math.sqrt(3.0) / 2.0
    return apothem + pontoon_width / 2.0, draft + pontoon_height / 2.0


def hexagon_spec(
    diameter_scale: float = 1.0,
    side_length: float | None = None,
    pontoon_width: float | None = None,
    pontoon_height: float | None = None,
    draft: float | None = None,
) -> LineSystemSpec:
    """The OC4 lines on the hexagon (baseline geometry unless given), diameter scaled by s."""
    hx = line_data()["hexagon"]
    r, z = hexagon_fairlead(
        hx["side_length_m"] if side_length is None else side_length,
        hx["pontoon_width_m"] if pontoon_width is None else pontoon_width,
        hx["pontoon_height_m"] if pontoon_height is None else pontoon_height,
        hx["draft_m"] if draft is None else draft,
    )
    return LineSystemSpec(
        name="OC4 DeepCwind lines on the hexagon",
        fairlead_radius=r,
        fairlead_z=z,
        diameter_scale=diameter_scale,
        **_common_kwargs(),
    )


class MooringSystem:
    """A MoorPy system with the platform as a coupled body; loads at any pose."""

    def __init__(self, spec: LineSystemSpec, n_segments: int = 40):
        import moorpy as mp

        self.spec = spec
        ms = mp.System(depth=spec.water_depth)
        ms.addLineType("chain", spec.scaled_diameter, spec.scaled_mass_per_length,
                       spec.scaled_axial_stiffness)  # fmt: skip
        body = ms.addBody(-1, np.zeros(6))
        for anchor, fair in zip(spec.anchors(), spec.fairleads(), strict=True):
            ms.addPoint(1, anchor)
            ms.addPoint(1, fair)
            body.attachPoint(len(ms.pointList), fair)
            ms.addLine(
                spec.length,
                "chain",
                nSegs=n_segments,
                pointA=len(ms.pointList) - 1,
                pointB=len(ms.pointList),
                cb=spec.seabed_friction,
            )
        ms.initialize()
        self.system = ms
        self.body = body

    def solve(self, pose: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Loads (Fx, Fy, Fz, Mx, My, Mz) and fairlead tensions at ``pose`` (x y z roll pitch yaw).

        Loads act on the platform, global frame, about the reference point at its current
        position [N, N·m]; tensions are at the fairleads [N].
        """
        pose = np.asarray(pose, dtype=float)
        if pose.shape != (6,):
            raise HexsimInputError("pose", f"must have 6 components, got shape {pose.shape}")
        check_finite_array("pose", pose)
        self.body.setPosition(pose)
        for line in self.system.lineList:
            line.staticSolve()
        f6 = np.array(self.body.getForces(lines_only=True), dtype=float)
        tensions = np.array([line.TB for line in self.system.lineList], dtype=float)
        return f6, tensions


def vertical_pull_at_rest(spec: LineSystemSpec) -> float:
    """Downward pull of the mooring on the platform at rest [N] (positive down)."""
    f6, _ = MooringSystem(spec).solve(np.zeros(6))
    return -float(f6[2])


def stiffness_matrix(spec: LineSystemSpec, dx: float = 0.1, dth: float = 1e-3) -> NDArray:
    """6x6 mooring stiffness at rest, K = −dF/dpose by central differences."""
    ms = MooringSystem(spec)
    K = np.zeros((6, 6))
    for j in range(6):
        h = dx if j < 3 else dth
        e = np.zeros(6)
        e[j] = h
        K[:, j] = -(ms.solve(e)[0] - ms.solve(-e)[0]) / (2 * h)
    return K


def calibrate_diameter_scale(
    target_pull: float,
    spec: LineSystemSpec | None = None,
    bracket: tuple[float, float] = (0.2, 3.0),
) -> float:
    """Diameter scale factor s for which the vertical pull at rest equals ``target_pull`` [N].

    ``spec`` defaults to the baseline hexagon. Solved with Brent's method on the MoorPy pull.
    """
    from scipy.optimize import brentq

    check_positive("target_pull", target_pull)
    spec = hexagon_spec() if spec is None else spec

    def residual(s: float) -> float:
        return vertical_pull_at_rest(spec.with_scale(s)) - target_pull

    lo, hi = bracket
    if residual(lo) * residual(hi) > 0:
        raise HexsimInputError(
            "target_pull", f"{target_pull:.4g} N is not reachable with s in [{lo}, {hi}]"
        )
    return float(brentq(residual, lo, hi, xtol=1e-6))


def calibrated_hexagon_spec(target_pull: float | None = None, **geometry: float) -> LineSystemSpec:
    """The hexagon system calibrated to ``target_pull`` (default: the design's 1.05e6 N)."""
    if target_pull is None:
        target_pull = line_data()["hexagon"]["mooring_target_N"]
    base = hexagon_spec(**geometry)
    return base.with_scale(calibrate_diameter_scale(target_pull, base))
