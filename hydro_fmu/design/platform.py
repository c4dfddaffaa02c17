"""The platform design: the paper's vectors x_p, x_f, x_t plus what they leave fixed.

A ``Design`` is a flat frozen dataclass; its TOML form groups the fields in sections
(``[platform]``, ``[flap]``, ``[tower]``, ``[walls]``, ``[ballast]``, ``[mass]``, ``[materials]``,
``[mooring]``). ``load_design(path)`` / ``save_design(design, path)`` read and write it,
``baseline()`` is the packaged ``data/baseline.toml`` (the reading of the paper in
shared/design/baseline.md). ``validate`` refuses bad designs with ``HexsimInputError`` naming the
field (``<section>.<field>``).

Sign conventions: z up, origin on the still-water level at the platform centre; ``z_dr`` is the
keel's z coordinate (negative), ``z_fr`` the column top's (positive).

Choices not given by the paper (documented here, all parameters):

- steel wall thickness of platform and flaps ``walls.platform`` = ``walls.flap`` = 0.03 m
  (``DEFAULT_WALL``, chosen by the paper's "CG above CB"; see "Shell wall thickness" below);
- the tower is the OC4 floating tower of ``hexsim_common.tower`` (6.5 -> 3.87 m, walls 0.027
  -> 0.019 m, effective steel density 8,500 kg/m^3); its mass and centre of gravity come from
  the tapered-tube geometry (249.6 t at 43.35 m; the paper's 249 t at 43.34 m is kept as
  ``tower_mass_reference`` for comparison only);
- ballast per body kind: ``slurry`` (5,000 kg/m^3), ``water`` (sea water) or ``mix`` (a
  homogeneous mix, ``ballast.mix_slurry_fraction`` of slurry by volume);
- the RNA is a point mass at the tower top plus ``mass.rna_offset_z`` (0: 87.6 m above SWL);
- hinge clearance above the pontoon top: ``w_f/2 sin 60 deg`` unless ``flap.hinge_clearance``
  is given (> 0);
- a flap "fits on its side" while it does not overlap its neighbours: it may overhang the side's
  vertices (the paper's sensitivity study pairs l_f = 25 m with l_s = 22.98 m and l_f = 30 m
  with l_s = 28.73 m), so l_f > l_s alone is not refused.

Shell wall thickness (``walls.platform``, ``walls.flap``; the paper's b_wall^{p,f}, a design
variable it names but does not give). The mass budget is fixed by the buoyancy, so a thicker wall
moves mass from the ballast at the bottom of each body into steel spread over its whole shell and
raises the centre of gravity; the outer geometry, hence the centre of buoyancy and the waterplane,
does not change, and every upright GM falls by exactly the rise of z_G. The paper states that the
assembled system's CG lies above its CB ("the COG of the assembled system lies above the COB"). On
the baseline (both walls equal, slurry): z_G - z_B = -0.40 m at 2 cm, 0 at 2.77 cm, +0.12 m at 3
cm, +0.64 m at 4 cm, +1.70 m at 6 cm. The paper's statement chooses the default, 0.03 m
(``DEFAULT_WALL``): the smallest whole-centimetre plate with the CG above the CB. At 3 cm the
flaps' hinge resonance moves from 14.1 to 14.8 s and the collective flap mode (the three flaps in
phase) to 15.3 s with 1.0 % damping (roots of the BEM frequency-domain system, PTO at K_p,opt of
14.7 s); both radiation paths are stable there and within 1 % of the frequency domain at the
database periods 6.1-14.7 s for steps 0.01-0.1 s (the convolution kernel's prior is the passive
state-space fit, hydro_fmu.timedomain.radiation); between database frequencies near the 15.3 s mode
the frequency domain's linearly interpolated A, B are no reference (14.8 s: state space 1.3 %,
convolution 6 % from it). Study (a)'s slurry stable range (2.5 deg grid) is +-47.5 deg at 1-2 cm,
45 at 3, 42.5 at 4-5, 40 at 6 (the paper's +-40), 37.5 at 7, 35 at 8 cm. But 6 cm (the OC4 semi's
offset-column wall in NREL's RAFT model) nearly triples each flap's inertia about its hinge and
cuts its hinge stiffness by 30 %: the paper preset's flap-pitch at theta1 = -/+55 deg becomes +4.90
/ -4.23 deg (paper +5.54 / -5.24; 3 cm: +5.84 / -5.23, 2 cm: +6.00 / -5.58) and its WEC power at 0
deg 0.37 MW (paper 0.51; 3 cm: 0.44, 2 cm: 0.47).
The sweep: ``hydro_fmu.design.stability.wall_thickness_sensitivity``,
``hexsim stability walls``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from hexsim_common import tower
from hexsim_common.constants import RHO_SLURRY, RHO_STEEL, RHO_WATER, G
from hexsim_common.errors import HexsimInputError, check_finite

BALLAST_KINDS = ("slurry", "water", "mix")
DEFAULT_WALL = 0.03  # steel shell wall of platform and flaps [m] (see the module docstring)

# field name -> (TOML section, key in the section)
_LAYOUT: dict[str, tuple[str, str]] = {
    "z_dr": ("platform", "z_dr"),
    "z_fr": ("platform", "z_fr"),
    "l_s": ("platform", "l_s"),
    "w_xy": ("platform", "w_xy"),
    "w_z": ("platform", "w_z"),
    "d_c": ("platform", "d_c"),
    "l_f": ("flap", "l_f"),
    "h_f": ("flap", "h_f"),
    "w_f": ("flap", "w_f"),
    "hinge_clearance": ("flap", "hinge_clearance"),
    "l_t": ("tower", "l_t"),
    "d_b": ("tower", "d_b"),
    "d_t": ("tower", "d_t"),
    "b_b": ("tower", "b_b"),
    "b_t": ("tower", "b_t"),
    "rho_tower": ("tower", "rho_tower"),
    "tower_mass_reference": ("tower", "mass_reference"),
    "tower_cog_reference": ("tower", "cog_z_reference"),
    "wall_platform": ("walls", "platform"),
    "wall_flap": ("walls", "flap"),
    "ballast_platform": ("ballast", "platform"),
    "ballast_flaps": ("ballast", "flaps"),
    "mix_slurry_fraction": ("ballast", "mix_slurry_fraction"),
    "platform_mass_fraction": ("mass", "platform_fraction"),
    "rna_mass": ("mass", "rna_mass"),
    "rna_offset_z": ("mass", "rna_offset_z"),
    "rho_water": ("materials", "rho_water"),
    "rho_steel": ("materials", "rho_steel"),
    "rho_slurry": ("materials", "rho_slurry"),
    "g": ("materials", "g"),
    "mooring_reference_buoyancy": ("mooring", "reference_buoyancy_N"),
    "mooring_reference_pull": ("mooring", "reference_pull_N"),
}


@dataclass(frozen=True)
class Design:
    """One hybrid-platform design (SI units). Defaults are the paper's baseline."""

    # x_p: platform
    z_dr: float = -20.0  # keel z [m] (negative: draft 20 m)
    z_fr: float = 10.0  # column top z above SWL [m]
    l_s: float = 28.73  # hexagon side = circumradius [m]
    w_xy: float = 2.0  # pontoon and spoke width [m]
    w_z: float = 1.0  # pontoon and spoke height [m]
    d_c: float = 5.5  # central column diameter [m]
    # x_f: flaps
    l_f: float = 25.0  # along the side [m]
    h_f: float = 22.0  # height [m]
    w_f: float = 5.5  # radial thickness [m]
    hinge_clearance: float = 0.0  # hinge above pontoon top [m]; 0 -> w_f/2 sin 60 deg
    # x_t: tower
    l_t: float = tower.TOP_HEIGHT - tower.BASE_HEIGHT  # from z_fr to the tower top [m]
    d_b: float = tower.BASE_DIAMETER  # outer diameter at base [m] (OC4: 6.5)
    d_t: float = tower.TOP_DIAMETER  # outer diameter at top [m]
    b_b: float = tower.BASE_THICKNESS  # wall at base [m]
    b_t: float = tower.TOP_THICKNESS  # wall at top [m]
    rho_tower: float = tower.DENSITY  # effective tower steel density [kg/m^3] (NREL 5 MW)
    tower_mass_reference: float = 249.0e3  # paper's tower mass [kg] (comparison only)
    tower_cog_reference: float = 43.34  # paper's tower cog above SWL [m] (comparison only)
    # fixed
    wall_platform: float = DEFAULT_WALL  # platform steel shell wall [m]
    wall_flap: float = DEFAULT_WALL  # flap steel shell wall [m]
    ballast_platform: str = "slurry"
    ballast_flaps: str = "slurry"
    mix_slurry_fraction: float = 0.5  # volume fraction of slurry in a 'mix' ballast
    platform_mass_fraction: float = 0.4  # m_p^f; flaps get m_f^f = 1 - m_p^f
    rna_mass: float = 350.0e3  # [kg]
    rna_offset_z: float = 0.0  # RNA cog above the tower top [m]
    rho_water: float = RHO_WATER
    rho_steel: float = RHO_STEEL
    rho_slurry: float = RHO_SLURRY
    g: float = G
    mooring_reference_buoyancy: float = 1.3994e8  # OC4 semi buoyancy [N]
    mooring_reference_pull: float = 1.839e6  # OC4 semi mooring vertical pull at rest [N]

    # ---- derived quantities -------------------------------------------------------------
    @property
    def flap_mass_fraction(self) -> float:
        """m_f^f = 1 - m_p^f (the fractions sum to one)."""
        return 1.0 - self.platform_mass_fraction

    @property
    def clearance(self) -> float:
        """Hinge height above the pontoon top [m]."""
        if self.hinge_clearance > 0:
            return self.hinge_clearance
        return 0.5 * self.w_f * math.sin(math.radians(60.0))

    @property
    def z_hinge(self) -> float:
        """z of the flap hinges (centre of the flaps' bottom faces) at rest [m]."""
        return self.z_dr + self.w_z + self.clearance

    @property
    def apothem(self) -> float:
        return self.l_s * math.sqrt(3.0) / 2.0

    @property
    def footprint(self) -> float:
        """Hexagon area (3 sqrt 3 / 2) l_s^2 [m^2]."""
        return 1.5 * math.sqrt(3.0) * self.l_s**2

    @property
    def tower_top_z(self) -> float:
        return self.z_fr + self.l_t

    def ballast_density(self, kind: str) -> float:
        """Density [kg/m^3] of a ballast kind."""
        if kind == "slurry":
            return self.rho_slurry
        if kind == "water":
            return self.rho_water
        if kind == "mix":
            f = self.mix_slurry_fraction
            return f * self.rho_slurry + (1.0 - f) * self.rho_water
        raise HexsimInputError("ballast", f"unknown kind {kind!r}, expected one of {BALLAST_KINDS}")

    def replace(self, **changes: Any) -> Design:
        """A copy with some fields changed (validated)."""
        d = dataclasses.replace(self, **changes)
        validate(d)
        return d

    def with_walls(self, thickness: float) -> Design:
        """The same design with platform and flap shell walls of ``thickness`` [m]."""
        return self.replace(wall_platform=thickness, wall_flap=thickness)

    def with_ballast(self, kind: str) -> Design:
        """The same design with both platform and flap ballast of ``kind``."""
        return self.replace(ballast_platform=kind, ballast_flaps=kind)


def field_label(name: str) -> str:
    """'section.key' of a Design field, as written in the TOML file."""
    sec, key = _LAYOUT[name]
    return f"{sec}.{key}"


def validate(d: Design) -> None:
    """Raise HexsimInputError naming the first bad field (geometry only; ballast fit: mass.py)."""

    def pos(name: str, allow_zero: bool = False) -> float:
        x = check_finite(field_label(name), getattr(d, name))
        if x < 0 or (x == 0 and not allow_zero):
            bound = ">= 0" if allow_zero else "> 0"
            raise HexsimInputError(field_label(name), f"must be {bound}, got {x}")
        return x

    for name in ("l_s", "w_xy", "w_z", "d_c", "l_f", "h_f", "w_f", "l_t", "d_b", "d_t"):
        pos(name)
    for name in ("b_b", "b_t", "wall_platform", "wall_flap", "rho_water", "rho_steel"):
        pos(name)
    for name in ("rho_slurry", "rho_tower", "g", "mooring_reference_buoyancy"):
        pos(name)
    for name in ("hinge_clearance", "rna_mass", "mooring_reference_pull"):
        pos(name, allow_zero=True)
    check_finite(field_label("rna_offset_z"), d.rna_offset_z)
    check_finite(field_label("tower_mass_reference"), d.tower_mass_reference)
    check_finite(field_label("tower_cog_reference"), d.tower_cog_reference)
    z_dr = check_finite(field_label("z_dr"), d.z_dr)
    z_fr = check_finite(field_label("z_fr"), d.z_fr)
    if z_dr >= 0:
        raise HexsimInputError(field_label("z_dr"), f"keel must be below the SWL (< 0), got {z_dr}")
    if z_fr <= 0:
        raise HexsimInputError(field_label("z_fr"), f"column top must be above the SWL, got {z_fr}")
    if d.z_dr + d.w_z >= 0:
        raise HexsimInputError(
            field_label("w_z"), f"pontoons must be submerged: z_dr + w_z = {d.z_dr + d.w_z} >= 0"
        )
    if d.w_xy >= d.d_c:
        raise HexsimInputError(
            field_label("w_xy"), f"spokes ({d.w_xy} m) must be narrower than the column ({d.d_c} m)"
        )
    if d.d_c / 2 + d.w_xy >= d.apothem - d.w_xy / 2:
        raise HexsimInputError(field_label("d_c"), "column and spokes do not fit inside the ring")
    if _flaps_overlap(d):
        raise HexsimInputError(
            field_label("l_f"),
            f"flaps of {d.l_f} m do not fit on the hexagon sides ({d.l_s} m): neighbouring flaps "
            "overlap across the empty side",
        )
    if d.w_f >= d.apothem:
        raise HexsimInputError(field_label("w_f"), "flap thickness exceeds the apothem")
    for name, wall, dims in (
        ("wall_platform", d.wall_platform, (d.w_xy, d.w_z, d.d_c)),
        ("wall_flap", d.wall_flap, (d.l_f, d.h_f, d.w_f)),
    ):
        if 2 * wall >= min(dims):
            raise HexsimInputError(
                field_label(name),
                f"shell wall {wall} m leaves no inside (must be < {min(dims) / 2:g} m, half the "
                "body's smallest dimension)",
            )
    if 2 * max(d.b_b, d.b_t) >= min(d.d_b, d.d_t):
        raise HexsimInputError(field_label("b_b"), "tower wall thicker than its radius")
    for name in ("ballast_platform", "ballast_flaps"):
        kind = getattr(d, name)
        if kind not in BALLAST_KINDS:
            raise HexsimInputError(
                field_label(name), f"unknown ballast {kind!r}, expected one of {BALLAST_KINDS}"
            )
    for name in ("mix_slurry_fraction", "platform_mass_fraction"):
        x = check_finite(field_label(name), getattr(d, name))
        if not 0.0 <= x <= 1.0:
            raise HexsimInputError(field_label(name), f"must be within [0, 1], got {x}")


def _flaps_overlap(d: Design) -> bool:
    """Do the plan rectangles of two neighbouring upright flaps intersect (separating axes)?

    Flaps may overhang their side's vertices (the paper's sensitivity study has l_f up to
    1.3 l_s); they do not fit once flap 1 (side 180 deg) and flap 2 (side 300 deg) overlap.
    """

    def rect(az: float) -> list[tuple[float, float]]:
        c, s = math.cos(math.radians(az)), math.sin(math.radians(az))
        pts = []
        for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            r = d.apothem + u * d.w_f / 2
            t = v * d.l_f / 2
            pts.append((r * c - t * s, r * s + t * c))
        return pts

    A, B = rect(180.0), rect(300.0)
    for poly in (A, B):
        for i in range(4):
            (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % 4]
            nx, ny = y1 - y0, x0 - x1
            pa = [nx * x + ny * y for x, y in A]
            pb = [nx * x + ny * y for x, y in B]
            if max(pa) <= min(pb) or max(pb) <= min(pa):
                return False
    return True


# ---- TOML -------------------------------------------------------------------------------


def design_from_dict(data: dict[str, Any], source: str = "design") -> Design:
    """Build and validate a Design from the sectioned TOML dict (unknown keys are refused)."""
    by_key = {v: k for k, v in _LAYOUT.items()}
    kwargs: dict[str, Any] = {}
    for sec, table in data.items():
        if not isinstance(table, dict):
            raise HexsimInputError(f"{source}: {sec}", "expected a [section] table")
        for key, value in table.items():
            name = by_key.get((sec, key))
            if name is None:
                raise HexsimInputError(f"{sec}.{key}", f"unknown design field in {source}")
            kwargs[name] = value
    types = {f.name: f.type for f in fields(Design)}
    for name, value in kwargs.items():
        if types[name] in ("float", float):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise HexsimInputError(field_label(name), f"must be a number, got {value!r}")
            kwargs[name] = float(value)
        elif not isinstance(value, str):
            raise HexsimInputError(field_label(name), f"must be a string, got {value!r}")
    d = Design(**kwargs)
    validate(d)
    return d


def design_to_dict(d: Design) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for f in fields(Design):
        sec, key = _LAYOUT[f.name]
        out.setdefault(sec, {})[key] = getattr(d, f.name)
    return out


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v)
    return str(v)


def design_to_toml(d: Design) -> str:
    """The design as TOML text (round-trips through load)."""
    lines = ["# hexsim platform design (SI units); see hydro_fmu/design/platform.py"]
    for sec, table in design_to_dict(d).items():
        lines.append(f"\n[{sec}]")
        lines.extend(f"{k} = {_toml_value(v)}" for k, v in table.items())
    return "\n".join(lines) + "\n"


def load_design(path: str | Path) -> Design:
    """Read a design TOML file; missing fields take the baseline values."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise HexsimInputError(str(p), "design file not found") from None
    except tomllib.TOMLDecodeError as e:
        raise HexsimInputError(str(p), f"not valid TOML: {e}") from None
    return design_from_dict(data, source=str(p))


def save_design(d: Design, path: str | Path) -> None:
    Path(path).write_text(design_to_toml(d))


def baseline() -> Design:
    """The packaged baseline design (hydro_fmu/data/baseline.toml)."""
    text = (Path(__file__).resolve().parent.parent / "data" / "baseline.toml").read_text()
    return design_from_dict(tomllib.loads(text), source="baseline.toml")
