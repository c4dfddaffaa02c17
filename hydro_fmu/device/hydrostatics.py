"""Exact nonlinear hydrostatics of a device's bodies from their hull meshes, at any pose.

Each body with a ``hydrostatics_mesh`` (STL in the body's own frame, origin at its centre of
gravity at rest, as WEC-Sim's meshes; outward normals) is posed by the joint tree
(``DeviceKinematics.poses``: x = R x_rest + t), its triangles are clipped exactly by the
still-water plane z = 0 (``design.geometry.clip_triangles``) and the pressure p = -rho g z is
integrated exactly over the wetted triangles (p is linear on a flat triangle):

    F = sum rho g z_c a,   M_r = sum rho g (S - r z_c) x a,   S = (sum_k z_k x_k + 9 z_c c) / 12

(a the triangle's area vector, c its centroid, z_c = c_z, x_k its vertices; S A = int z x dA),
the moment about the body's posed reference point. The hull need not be closed above the
waterline. The body's weight m g acts at its posed cog (``hydrostatics_mass``,
``hydrostatics_cog`` if the device file gives them: a statics model's own mass allocation).
The generalized force is Q(q) = J(q)^T F_b (``DeviceKinematics.body_map_at``: the
virtual-work map at the pose).
Bodies without a mesh and without hydrodynamics contribute their weight; a moving body with
hydrodynamics but no mesh is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hydro_fmu.device.bem import read_stl_triangles

if TYPE_CHECKING:
    from hydro_fmu.device.model import DeviceModel

Array = NDArray[np.float64]


def _pressure_sums(v: Array, weight: Array | None = None) -> Array:
    """(6,) sum over triangles of (z_c a, S x a), triangles as vertex components v (3 comps,
    3 vertices, T) wholly below z = 0, each weighted by ``weight`` (T,) if given."""
    x, y, z = v[0], v[1], v[2]
    ex1, ey1, ez1 = x[1] - x[0], y[1] - y[0], z[1] - z[0]
    ex2, ey2, ez2 = x[2] - x[0], y[2] - y[0], z[2] - z[0]
    ax = 0.5 * (ey1 * ez2 - ez1 * ey2)
    ay = 0.5 * (ez1 * ex2 - ex1 * ez2)
    az = 0.5 * (ex1 * ey2 - ey1 * ex2)
    zs = z[0] + z[1] + z[2]
    if weight is not None:
        ax, ay, az = ax * weight, ay * weight, az * weight
    # S = (sum_k z_k x_k + (sum z)(sum x)) / 12 per component
    sx = (z[0] * x[0] + z[1] * x[1] + z[2] * x[2] + zs * (x[0] + x[1] + x[2])) / 12.0
    sy = (z[0] * y[0] + z[1] * y[1] + z[2] * y[2] + zs * (y[0] + y[1] + y[2])) / 12.0
    sz = (z[0] * z[0] + z[1] * z[1] + z[2] * z[2] + zs * zs) / 12.0
    zc = zs / 3.0
    return np.array(
        [
            zc @ ax, zc @ ay, zc @ az,
            sy @ az - sz @ ay, sz @ ax - sx @ az, sx @ ay - sy @ ax,
        ]
    )  # fmt: skip


def _clipped(v: Array, below: Array) -> tuple[Array, Array]:
    """The wetted parts of triangles v (3 comps, 3 vertices, T) cut by z = 0 (``below``: (3, T)
    vertices at z <= 0): two triangle sets (the second weighted 0 where one triangle is enough),
    orientation kept."""
    k = below.sum(axis=0)
    odd = np.where(k == 1, np.argmax(below, axis=0), np.argmax(~below, axis=0))  # alone on its side
    order = (odd[None, :] + np.arange(3)[:, None]) % 3  # (3, T) vertex order, cyclic
    r = np.take_along_axis(v, order[None, :, :], axis=1)
    v0, v1, v2 = r[:, 0], r[:, 1], r[:, 2]
    p01 = v0 + (-v0[2] / (v1[2] - v0[2])) * (v1 - v0)
    p02 = v0 + (-v0[2] / (v2[2] - v0[2])) * (v2 - v0)
    one = k == 1  # v0 below: (v0, p01, p02); else v0 above: (p01, v1, v2) + (p01, v2, p02)
    first = np.stack([np.where(one, v0, p01), np.where(one, p01, v1), np.where(one, p02, v2)], 1)
    second = np.stack([p01, v2, p02], 1)
    return first, second


def wetted_wrench(tris: Array, ref: ArrayLike, rho: float, g: float) -> Array:
    """(6,) pressure force and moment about ``ref`` on the triangles (T, 3, 3) (global, posed;
    outward normals) below z = 0: exact per triangle (only those cut by z = 0 clipped)."""
    return _wrench(np.ascontiguousarray(np.transpose(tris, (2, 1, 0))), ref, rho, g)


def _wrench(v: Array, ref: ArrayLike, rho: float, g: float) -> Array:
    """``wetted_wrench`` of triangles as vertex components v (3 comps, 3 vertices, T)."""
    below = v[2] <= 0.0
    k = below.sum(axis=0)
    cut = np.flatnonzero((k == 1) | (k == 2))
    if len(cut):
        first, second = _clipped(v[:, :, cut], below[:, cut])
        v = np.concatenate([v, first, second], axis=2)
        k = np.concatenate([k, np.full(len(cut), 3), np.where(k[cut] == 2, 3, 0)])
    out = _pressure_sums(v, (k == 3).astype(float))
    out *= rho * g
    r = np.asarray(ref, dtype=float)
    f = out[0:3]
    out[3:6] -= np.array(
        [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
    )
    return out


def mesh_volume(tris: Array) -> float:
    """Enclosed volume of a closed mesh (positive for outward normals)."""
    a = 0.5 * np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return float(np.einsum("tc,tc->", tris.mean(axis=1), a) / 3.0)


@dataclass
class BodyHull:
    index: int  # device body
    tris: Array  # (T, 3, 3) at rest, global
    flat: Array  # (3, 3 T) the same as components (x, y, z) of vertex k of triangle i at k T + i


class MeshHydrostatics:
    """Buoyancy (from the bodies' meshes) and weight of a device at any pose q."""

    def __init__(self, model: DeviceModel):
        """``model``: a ``DeviceModel``; its bodies that move need a mesh if they have
        hydrodynamics (the error lists every one that has none)."""
        dev = self.device = model.device
        self.kin = model.kin
        self.rho, self.g = model.db.rho, model.db.g
        own = zip(model.masses, dev.bodies, strict=True)
        self.masses = np.array([m if b.hydrostatics_mass is None else b.hydrostatics_mass
                                for m, b in own])  # fmt: skip
        self.cogs = np.array([b.cog if b.hydrostatics_cog is None else b.hydrostatics_cog
                              for b in dev.bodies])  # fmt: skip
        moving = np.abs(self.kin.body_map()).reshape(len(dev.bodies), -1).max(axis=1) > 0
        self.moving = moving
        self.hulls: list[BodyHull] = []
        errors = []
        for i, b in enumerate(dev.bodies):
            if not moving[i]:
                continue
            if b.hydrostatics_mesh is None and b.hull is None:
                if model.db_index[i] is not None:
                    errors.append(
                        HexsimInputError(
                            f"body {b.name}.hydrostatics_mesh",
                            "nonlinear hydrostatics need a hull mesh for every moving body "
                            "with hydrodynamics; this one has none",
                        )
                    )
                continue
            hull = read_stl_triangles(b.hydrostatics_mesh) if b.hull is None else b.hull
            tris = hull + b.cog
            vol = mesh_volume(tris)
            if not vol > 0:
                label = "its hull" if b.hull is not None else b.hydrostatics_mesh.name
                errors.append(
                    HexsimInputError(
                        f"body {b.name}.hydrostatics_mesh",
                        f"{label} encloses {vol:.4g} m^3: normals must point outward",
                    )
                )
                continue
            flat = np.ascontiguousarray(np.transpose(tris, (2, 1, 0)).reshape(3, -1))
            self.hulls.append(BodyHull(i, tris, flat))
        if errors:
            raise HexsimInputErrors(errors, context=f"device {dev.name} nonlinear hydrostatics")

    def body_wrenches(self, q: ArrayLike, poses: list | None = None) -> Array:
        """(nb, 6) buoyancy + weight of each body at q, about its posed reference point
        (zero for bodies that do not move; ``poses``: ``kin.poses(q)`` if already made)."""
        poses = self.kin.poses(q) if poses is None else poses
        out = np.zeros((len(self.device.bodies), 6))
        for i in np.flatnonzero(self.moving):
            R, t = poses[i]
            ref = R @ self.kin.reference_points[i] + t
            w = -self.masses[i] * self.g
            d = R @ self.cogs[i] + t - ref
            out[i, 2] = w
            out[i, 3:5] = d[1] * w, -d[0] * w  # d x (0, 0, w)
        for h in self.hulls:
            R, t = poses[h.index]
            ref = R @ self.kin.reference_points[h.index] + t
            v = (R @ h.flat + t[:, None]).reshape(3, 3, -1)
            out[h.index] += _wrench(v, ref, self.rho, self.g)
        return out

    def generalized_force(self, q: ArrayLike) -> Array:
        """(n_q,) Q(q) = J(q)^T F_b of buoyancy and weight."""
        q = np.asarray(q, dtype=float)
        poses = self.kin.poses(q)
        return self.kin.body_map_at(q, poses).T @ self.body_wrenches(q, poses).ravel()

    def stiffness(self, q: ArrayLike | None = None, h: float = 1e-4) -> Array:
        """(n_q, n_q) -dQ/dq at q (default rest) by central differences."""
        n = self.kin.n_q
        q = np.zeros(n) if q is None else np.asarray(q, dtype=float)
        K = np.zeros((n, n))
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            K[:, j] = -(self.generalized_force(q + e) - self.generalized_force(q - e)) / (2 * h)
        return K
