"""Hull meshes of a device (STL) and a capytaine solve of them at a few frequencies (cached).

WEC-Sim's STL files are in each body's own frame (origin at its centre of gravity), so a mesh is
placed in the water by ``offset``. The solve radiates the 6 rigid DOFs of every body about its
reference point and diffracts the given headings; the result (capytaine's dataset) is cached as
netCDF under the hexsim cache (``$HEXSIM_CACHE_DIR`` or ~/.cache/hexsim, ``device-bem``), keyed
by the meshes' bytes and every setting.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hexsim_common.cache import cache_dir
from hexsim_common.errors import HexsimInputError

Array = NDArray[np.float64]
FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def read_stl_triangles(path: str | Path) -> Array:
    """(n, 3, 3) triangles of an STL file (ASCII or binary)."""
    path = Path(path)
    if not path.exists():
        raise HexsimInputError("mesh file", f"{path} does not exist")
    raw = path.read_bytes()
    if raw[:5].lower() == b"solid" and b"facet" in raw[:1000]:
        pattern = rf"vertex\s+({FLOAT})\s+({FLOAT})\s+({FLOAT})"
        v = np.array(re.findall(pattern, raw.decode(errors="replace")), dtype=float)
        if len(v) == 0 or len(v) % 3:
            raise HexsimInputError("mesh file", f"{path}: no whole triangles in the ASCII STL")
        return v.reshape(-1, 3, 3)
    n = int(np.frombuffer(raw[80:84], dtype="<u4")[0])
    if len(raw) < 84 + 50 * n:
        raise HexsimInputError("mesh file", f"{path}: binary STL shorter than its {n} triangles")
    rec = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    return np.frombuffer(raw[84 : 84 + 50 * n], dtype=rec)["v"].astype(float)


def write_ascii_stl(path: str | Path, tris: Array, name: str = "hull") -> Path:
    """Write triangles (n, 3, 3) as an ASCII STL, every coordinate to the bit (``repr``)."""
    rows = [f"solid {name}"]
    for t in np.asarray(tris, dtype=float):
        rows += ["facet normal 0 0 0", "outer loop"]
        rows += [f"vertex {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in t]
        rows += ["endloop", "endfacet"]
    path = Path(path)
    path.write_text("\n".join(rows + [f"endsolid {name}", ""]))
    return path


def stl_mesh(path: str | Path, offset: Sequence[float] = (0.0, 0.0, 0.0), name: str = ""):
    """capytaine Mesh of an STL file translated by ``offset`` (duplicate vertices merged)."""
    import capytaine as cpt

    tri = read_stl_triangles(path) + np.asarray(offset, dtype=float)
    allv = tri.reshape(-1, 3)
    key = np.round(allv / 1e-6).astype(np.int64)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return cpt.Mesh(allv[first], inverse.reshape(-1, 3), name=name or Path(path).stem)


def solve_meshes(
    meshes: Sequence[tuple[str, str | Path, Sequence[float], Sequence[float]]],
    omegas: Sequence[float],
    headings: Sequence[float] = (0.0,),
    water_depth: float = np.inf,
    rho: float = 1000.0,
    g: float = 9.81,
):
    """capytaine dataset of bodies (name, STL path, offset, reference point) solved together."""
    import capytaine as cpt
    import xarray as xr

    from hydro_fmu.io.bemio import read_capytaine_netcdf, write_capytaine_netcdf

    payload = {
        "capytaine": cpt.__version__,
        "meshes": [
            [
                n,
                hashlib.sha256(Path(p).read_bytes()).hexdigest(),
                list(map(float, o)),
                list(map(float, r)),
            ]
            for n, p, o, r in meshes
        ],
        "omegas": list(map(float, omegas)),
        "headings": list(map(float, headings)),
        "depth": str(water_depth),
        "rho": rho,
        "g": g,
    }
    key = hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:32]
    path = cache_dir("device-bem") / f"{key}.nc"
    if path.exists():
        return read_capytaine_netcdf(path)
    bodies = []
    for name, p, offset, ref in meshes:
        mesh = stl_mesh(p, offset, name)
        body = cpt.FloatingBody(
            mesh=mesh,
            dofs=cpt.rigid_body_dofs(rotation_center=tuple(ref)),
            center_of_mass=tuple(ref),
            name=name,
        )
        bodies.append(body.immersed_part())
    multibody = bodies[0] if len(bodies) == 1 else cpt.Multibody(bodies)
    test = xr.Dataset(
        coords={
            "omega": np.asarray(omegas, dtype=float),
            "radiating_dof": list(multibody.dofs),
            "wave_direction": np.asarray(headings, dtype=float),
            "water_depth": [water_depth],
            "rho": [rho],
            "g": [g],
        }
    )
    ds = cpt.BEMSolver().fill_dataset(test, multibody, hydrostatics=False, progress_bar=False)
    tmp = path.with_suffix(f".tmp{os.getpid()}.nc")
    write_capytaine_netcdf(ds, tmp)
    os.replace(tmp, path)
    return ds
