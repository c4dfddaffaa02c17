"""Derived geometry of a design: directions, hinges, and the bodies as vertical convex prisms.

Every body is a union of non-overlapping closed convex prisms (a plan polygon extruded between
two heights, in the body's rest pose, global coordinates):

- platform: six ring pontoons (mitred trapezoids between the hexagons of apothem a -/+ w_xy/2),
  six radial spokes (pentagons: a rectangle from the column to the ring plus a tip that fills the
  ring's inner corner exactly), the central column as an equal-area polygon in two prisms (inside
  the pontoon layer, and above it to z_fr); the column polygon has vertices where the spokes meet
  it, so each spoke's end face is exactly one column facet;
- flap i: a box l_f x w_f x h_f standing on side n_i, bottom face centred on the hinge.

Faces shared by two prisms are flagged ``exterior=False``: the hydrostatics integrates over all
faces of every (closed) prism, where shared faces cancel; the BEM meshes use only exterior faces,
i.e. the wetted surface of the union without internal walls.

Directions: side normals at 0, 60, ..., 300 deg; flap normals at 180 deg (flap 1), 300 deg
(flap 2), 60 deg (flap 3); hinge points h_i = a n_i + z_hinge z; hinge axes e_i = n_i x z
(hydro_fmu.timedomain.kinematics: positive theta turns the flap top toward the centre).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hydro_fmu.design.platform import Design
from hydro_fmu.timedomain.kinematics import hinge_axes_from_normals

Array = NDArray[np.float64]
BODY_NAMES = ("platform", "flap1", "flap2", "flap3")
FLAP_AZIMUTHS_DEG = (180.0, 300.0, 60.0)
SIDE_AZIMUTHS_DEG = (0.0, 60.0, 120.0, 180.0, 240.0, 300.0)
SPOKE_AZIMUTHS_DEG = (30.0, 90.0, 150.0, 210.0, 270.0, 330.0)


def unit(azimuth_deg: float) -> Array:
    a = math.radians(azimuth_deg)
    return np.array([math.cos(a), math.sin(a), 0.0])


@dataclass(frozen=True)
class Prism:
    """Closed convex vertical prism: CCW plan polygon (n, 2) extruded from z0 to z1.

    ``side_exterior[i]`` flags the side face on edge (i, i+1); ``bottom``/``top`` flags the caps.
    """

    polygon: Array
    z0: float
    z1: float
    side_exterior: tuple[bool, ...]
    bottom_exterior: bool = True
    top_exterior: bool = True
    name: str = ""
    cap: str = "fan"  # how meshes.py panels the caps: 'quad4' (first 4 vertices), 'spoke', 'fan'

    @property
    def plan_area(self) -> float:
        x, y = self.polygon[:, 0], self.polygon[:, 1]
        return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    @property
    def volume(self) -> float:
        return self.plan_area * (self.z1 - self.z0)

    def triangles(self) -> Array:
        """(T, 3, 3) triangles of the whole closed surface, outward (right-hand) orientation."""
        p = self.polygon
        n = len(p)
        lo = np.column_stack([p, np.full(n, self.z0)])
        hi = np.column_stack([p, np.full(n, self.z1)])
        tris = []
        for i in range(1, n - 1):
            tris.append((hi[0], hi[i], hi[i + 1]))  # top, normal +z
            tris.append((lo[0], lo[i + 1], lo[i]))  # bottom, normal -z
        for i in range(n):
            j = (i + 1) % n
            tris.append((lo[i], lo[j], hi[j]))
            tris.append((lo[i], hi[j], hi[i]))
        return np.array(tris, dtype=float)

    def faces(self) -> list[tuple[str, Array, bool]]:
        """Planar faces (kind, corners (k, 3) outward-ordered, exterior flag).

        kind 'top'/'bottom' (polygon) or 'side' (rectangle lo_i, lo_j, hi_j, hi_i).
        """
        p = self.polygon
        n = len(p)
        lo = np.column_stack([p, np.full(n, self.z0)])
        hi = np.column_stack([p, np.full(n, self.z1)])
        out = [("top", hi, self.top_exterior), ("bottom", lo[::-1], self.bottom_exterior)]
        for i in range(n):
            j = (i + 1) % n
            out.append(("side", np.array([lo[i], lo[j], hi[j], hi[i]]), self.side_exterior[i]))
        return out


def box_prism(length: float, breadth: float, z0: float, z1: float, centre=(0.0, 0.0)) -> Prism:
    """Box primitive: length along x, breadth along y, from z0 to z1, centred on ``centre``."""
    cx, cy = centre
    poly = np.array(
        [
            [cx - length / 2, cy - breadth / 2],
            [cx + length / 2, cy - breadth / 2],
            [cx + length / 2, cy + breadth / 2],
            [cx - length / 2, cy + breadth / 2],
        ]
    )
    return Prism(poly, z0, z1, (True,) * 4, name="box", cap="quad4")


def cylinder_prism(radius: float, z0: float, z1: float, n: int = 96, centre=(0.0, 0.0)) -> Prism:
    """Vertical cylinder primitive: regular n-gon of the circle's area, from z0 to z1."""
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    Rp = radius * math.sqrt(2 * math.pi / (n * math.sin(2 * math.pi / n)))
    poly = np.column_stack([np.cos(a), np.sin(a)]) * Rp + np.asarray(centre, dtype=float)
    return Prism(poly, z0, z1, (True,) * n, name="cylinder")


def _local_polygon(uv: list[tuple[float, float]], azimuth_deg: float) -> Array:
    """Plan polygon from local (u along the azimuth, v CCW-normal to it) coordinates."""
    n = unit(azimuth_deg)[:2]
    t = np.array([-n[1], n[0]])
    uv_arr = np.asarray(uv, dtype=float)
    return uv_arr[:, :1] * n + uv_arr[:, 1:] * t


def column_polygon(radius: float, w: float, per_gap: int) -> tuple[Array, Array, float]:
    """Equal-area column polygon with facets of width w at the spoke azimuths.

    Returns (polygon (n, 2), spoke_facet flags (n,), facet distance r0 from the centre).
    """
    R = radius
    for _ in range(4):  # fixed point: the polygon of radius R has the circle's area
        delta = math.asin(min(0.999, 0.5 * w / R))
        angles, flags = [], []
        for k, psi in enumerate(SPOKE_AZIMUTHS_DEG):
            a0 = math.radians(psi) - delta
            a1 = math.radians(psi) + delta
            nxt = math.radians(SPOKE_AZIMUTHS_DEG[(k + 1) % 6] + (360.0 if k == 5 else 0.0))
            angles += [a0, a1]
            flags += [True, False]  # edge a0->a1 is the spoke facet
            gap = np.linspace(a1, nxt - delta, per_gap + 2)[1:-1]
            angles += list(gap)
            flags += [False] * len(gap)
        ang = np.array(angles)
        poly = np.column_stack([np.cos(ang), np.sin(ang)]) * R
        x, y = poly[:, 0], poly[:, 1]
        area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        R = R * math.sqrt(math.pi * radius**2 / area)
    delta = math.asin(min(0.999, 0.5 * w / R))
    return poly, np.array(flags), R * math.cos(delta)


def platform_prisms(
    apothem: float,
    w: float,
    z_bottom: float,
    layer_h: float,
    z_top: float,
    d_c: float,
    per_gap: int = 8,
) -> list[Prism]:
    """Ring pontoons, spokes and column (outer surface, or the inside with shrunk sizes)."""
    z_layer = z_bottom + layer_h
    prisms = []
    u_i, u_o = apothem - w / 2, apothem + w / 2
    t30 = math.tan(math.radians(30.0))
    v_i, v_o = u_i * t30, u_o * t30
    s = w / math.sqrt(3.0)  # length of the ring's inner edge covered by a spoke tip, each end
    for az in SIDE_AZIMUTHS_DEG:
        uv = [(u_i, -v_i), (u_o, -v_o), (u_o, v_o), (u_i, v_i), (u_i, v_i - s), (u_i, -v_i + s)]
        prisms.append(
            Prism(
                _local_polygon(uv, az),
                z_bottom,
                z_layer,
                (False, True, False, False, True, False),
                name=f"pontoon{int(az)}",
                cap="quad4",
            )
        )
    col, spoke_flags, r0 = column_polygon(d_c / 2, w, per_gap)
    r_v = u_i / math.cos(math.radians(30.0))
    r1 = r_v - w / (2 * math.sqrt(3.0))
    for az in SPOKE_AZIMUTHS_DEG:
        uv = [(r0, -w / 2), (r1, -w / 2), (r_v, 0.0), (r1, w / 2), (r0, w / 2)]
        prisms.append(
            Prism(
                _local_polygon(uv, az),
                z_bottom,
                z_layer,
                (True, False, False, True, False),
                name=f"spoke{int(az)}",
                cap="spoke",
            )
        )
    prisms.append(
        Prism(col, z_bottom, z_layer, tuple(bool(not f) for f in spoke_flags), True, False, "col0")
    )
    prisms.append(Prism(col, z_layer, z_top, (True,) * len(col), False, True, "column"))
    return prisms


def flap_prism(azimuth_deg: float, apothem: float, l_f: float, w_f: float, z0: float, h: float):
    """Box flap standing on the side of outward normal ``azimuth_deg``."""
    u0, u1 = apothem - w_f / 2, apothem + w_f / 2
    uv = [(u0, -l_f / 2), (u1, -l_f / 2), (u1, l_f / 2), (u0, l_f / 2)]
    return Prism(_local_polygon(uv, azimuth_deg), z0, z0 + h, (True,) * 4, name="flap", cap="quad4")


@dataclass
class Geometry:
    """Derived geometry of a design (rest pose, global coordinates)."""

    design: Design
    side_normals: Array  # (6, 3)
    flap_normals: Array  # (3, 3)
    hinge_points: Array  # (3, 3)
    hinge_axes: Array  # (3, 3)
    bodies: list[list[Prism]] = field(default_factory=list)  # outer solids, 4 bodies
    insides: list[list[Prism]] = field(default_factory=list)  # inside of the steel walls

    @property
    def apothem(self) -> float:
        return self.design.apothem

    def body_volume(self, body: int) -> float:
        return sum(p.volume for p in self.bodies[body])

    def body_triangles(self, body: int, inside: bool = False) -> Array:
        prisms = self.insides[body] if inside else self.bodies[body]
        return np.concatenate([p.triangles() for p in prisms])


def build_geometry(design: Design, per_gap: int = 8) -> Geometry:
    """All derived geometry of ``design``; ``per_gap`` column vertices between spokes."""
    d = design
    a = d.apothem
    flap_normals = np.array([unit(az) for az in FLAP_AZIMUTHS_DEG])
    hinge_points = a * flap_normals + np.array([0.0, 0.0, d.z_hinge])
    geo = Geometry(
        design=d,
        side_normals=np.array([unit(az) for az in SIDE_AZIMUTHS_DEG]),
        flap_normals=flap_normals,
        hinge_points=hinge_points,
        hinge_axes=hinge_axes_from_normals(flap_normals),
    )
    geo.bodies.append(platform_prisms(a, d.w_xy, d.z_dr, d.w_z, d.z_fr, d.d_c, per_gap))
    t = d.wall_platform
    geo.insides.append(
        platform_prisms(a, d.w_xy - 2 * t, d.z_dr + t, d.w_z - 2 * t, d.z_fr - t, d.d_c - 2 * t)
    )
    tf = d.wall_flap
    for az in FLAP_AZIMUTHS_DEG:
        geo.bodies.append([flap_prism(az, a, d.l_f, d.w_f, d.z_hinge, d.h_f)])
        geo.insides.append(
            [flap_prism(az, a, d.l_f - 2 * tf, d.w_f - 2 * tf, d.z_hinge + tf, d.h_f - 2 * tf)]
        )
    return geo


# ---- exact integrals over closed triangulated surfaces clipped by a horizontal plane ---------
#
# For the solid below z = L bounded by a closed outward surface S, the divergence theorem with
# fields F = (0, 0, f(x, y, z) (z - L)) gives volume integrals as integrals over the part of S
# below L only, because the cap on z = L (where z - L = 0) contributes nothing. With z' = z - L:
#   V = int z' n_z dA,  int x dV = int x z' n_z dA,  int z' dV = int z'^2/2 n_z dA,
#   int x^2 dV = int x^2 z' n_z dA,  int x z' dV = int x z'^2/2 n_z dA,
#   int z'^2 dV = int z'^3/3 n_z dA, ...
# and the cap's own integrals (waterplane area and moments) from int_S g(x, y) n_z dA = 0:
#   A_w = -int_wet n_z dA,  int_cap x dA = -int_wet x n_z dA,
#   int_cap x^2 dA = -int_wet x^2 n_z dA.
# Triangles are clipped exactly (vectorised); the integrands are polynomials of degree <= 3,
# integrated exactly by a 6-point degree-4 rule.

_DUN_A = np.array([0.108103018168070, 0.816847572980459])
_DUN_B = np.array([0.445948490915965, 0.091576213509771])
_DUN_W = np.array([0.223381589678011, 0.109951743655322])
_BARY = np.array(
    [[a, b, b] for a, b in zip(_DUN_A, _DUN_B, strict=True)]
    + [[b, a, b] for a, b in zip(_DUN_A, _DUN_B, strict=True)]
    + [[b, b, a] for a, b in zip(_DUN_A, _DUN_B, strict=True)]
)
_BARY_W = np.concatenate([_DUN_W, _DUN_W, _DUN_W])  # sums to 1


def clip_triangles(tris: Array, level: float | Array = 0.0) -> Array:
    """Parts z <= level of triangles (..., T, 3, 3), as (..., 2T, 3, 3), orientation kept.

    Triangles wholly above give zero (degenerate) triangles, which integrate to nothing.
    ``level`` broadcasts over the leading dimensions (shape (...,)).
    """
    L = np.asarray(level, dtype=float)[..., None, None]
    z = tris[..., 2]
    below = z <= L
    k = below.sum(-1)
    odd = np.where(k == 1, np.argmax(below, -1), np.argmax(~below, -1))
    order = (odd[..., None] + np.arange(3)) % 3
    r = np.take_along_axis(tris, order[..., None], axis=-2)
    v0, v1, v2 = r[..., 0, :], r[..., 1, :], r[..., 2, :]
    z0, z1, z2 = v0[..., 2], v1[..., 2], v2[..., 2]
    Ls = L[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(z1 != z0, (Ls - z0) / (z1 - z0), 0.0)
        t2 = np.where(z2 != z0, (Ls - z0) / (z2 - z0), 0.0)
    p01 = v0 + t1[..., None] * (v1 - v0)
    p02 = v0 + t2[..., None] * (v2 - v0)
    c1 = (k == 1)[..., None, None]
    c2 = (k == 2)[..., None, None]
    c3 = (k == 3)[..., None, None]
    triA = np.where(c3, r, 0.0)
    triA = np.where(c1, np.stack([v0, p01, p02], -2), triA)
    triA = np.where(c2, np.stack([p01, v1, v2], -2), triA)
    triB = np.where(c2, np.stack([p01, v2, p02], -2), 0.0)
    return np.concatenate([triA, triB], axis=-3)


def _signed_area_z(tris: Array) -> Array:
    """The triangles' z components of their vector area (..., T)."""
    return 0.5 * (
        (tris[..., 1, 0] - tris[..., 0, 0]) * (tris[..., 2, 1] - tris[..., 0, 1])
        - (tris[..., 1, 1] - tris[..., 0, 1]) * (tris[..., 2, 0] - tris[..., 0, 0])
    )


def _points_and_sz(tris: Array, bary: Array) -> tuple[Array, Array]:
    pts = np.einsum("qk,...kc->...qc", bary, tris)  # (..., T, Q, 3)
    return pts, _signed_area_z(tris)


def solid_moments(tris: Array, level: float | Array = np.inf) -> dict[str, Array]:
    """Volume integrals of the solid below z = level enclosed by closed surfaces ``tris``.

    Returns 'volume', 'first' (.., 3) = int (x, y, z) dV and 'second' (.., 3, 3) = int r r^T dV.
    ``level`` = inf keeps the whole solid.
    """
    top = float(np.max(tris[..., 2])) + 1.0
    L = np.minimum(np.asarray(level, dtype=float), top)
    Lb = np.broadcast_to(L, tris.shape[:-3]) if tris.ndim > 3 else L
    c = clip_triangles(tris, Lb)
    pts, sz = _points_and_sz(c, _BARY)
    Lx = np.asarray(Lb, dtype=float)[..., None, None]
    x, y, zp = pts[..., 0], pts[..., 1], pts[..., 2] - Lx
    w = _BARY_W

    def integ(f):  # sum over triangles of S_z * mean(f)
        return np.sum(sz * np.tensordot(f, w, axes=([-1], [0])), axis=-1)

    V = integ(zp)
    fx, fy, fzp = integ(x * zp), integ(y * zp), integ(0.5 * zp**2)
    sxx, syy, szz = integ(x * x * zp), integ(y * y * zp), integ(zp**3 / 3.0)
    sxy, sxz, syz = integ(x * y * zp), integ(0.5 * x * zp**2), integ(0.5 * y * zp**2)
    Ls = np.asarray(Lb, dtype=float)
    fz = fzp + Ls * V
    szz_g = szz + 2 * Ls * fzp + Ls**2 * V
    sxz_g = sxz + Ls * fx
    syz_g = syz + Ls * fy
    first = np.stack([fx, fy, fz], -1)
    second = np.stack(
        [
            np.stack([sxx, sxy, sxz_g], -1),
            np.stack([sxy, syy, syz_g], -1),
            np.stack([sxz_g, syz_g, szz_g], -1),
        ],
        -2,
    )
    return {"volume": V, "first": first, "second": second}


def wet_integrals(tris: Array, segments: Array | None = None) -> dict[str, Array]:
    """Hydrostatic integrals of closed surfaces ``tris`` (..., T, 3, 3) cut by z = 0.

    'volume' V, 'first' int (x, y, z) dV of the submerged solid; waterplane 'area' A_w,
    'wp_first' (int x dA, int y dA), 'wp_second' (int x^2, int y^2, int xy dA).
    With ``segments`` (start index of each body's triangles, ascending from 0) every value gets
    a trailing body axis (sums per segment) instead of the total.
    """
    n = tris.shape[-3]
    c = clip_triangles(tris, 0.0)
    sz = _signed_area_z(c)
    pts = 0.5 * (c + c[..., [1, 2, 0], :])  # edge midpoints: degree-2 exact
    x, y, z = pts[..., 0], pts[..., 1], pts[..., 2]

    def mean(g: Array) -> Array:  # over the 3 midpoints
        return (g[..., 0] + g[..., 1] + g[..., 2]) / 3.0

    xz, yz = x * z, y * z
    f = [mean(z), mean(xz), mean(yz), mean(0.5 * z * z), np.ones(z.shape[:-1]), mean(x),
         mean(y), mean(x * x), mean(y * y), mean(x * y)]  # fmt: skip
    per_tri = sz[..., None] * np.stack(f, -1)  # (..., 2n, 10)
    per_tri = per_tri[..., :n, :] + per_tri[..., n:, :]
    if segments is None:
        tot = per_tri.sum(-2)  # (..., 10)
    else:
        tot = np.moveaxis(np.add.reduceat(per_tri, segments, axis=-2), -2, -1)  # (..., 10, nb)
    return {
        "volume": tot[..., 0, :] if segments is not None else tot[..., 0],
        "first": np.moveaxis(tot[..., 1:4, :], -2, -1) if segments is not None else tot[..., 1:4],
        "area": -(tot[..., 4, :] if segments is not None else tot[..., 4]),
        "wp_first": -(
            np.moveaxis(tot[..., 5:7, :], -2, -1) if segments is not None else tot[..., 5:7]
        ),
        "wp_second": -(
            np.moveaxis(tot[..., 7:10, :], -2, -1) if segments is not None else tot[..., 7:10]
        ),
    }
