"""On-disk cache of hydro databases, keyed by a hash of everything that determines them.

Key: SHA-256 of a canonical JSON of the design TOML, the mesh resolution, the BEM solver settings,
the capytaine version and the database format version. Folder: ``$HEXSIM_CACHE_DIR`` or
``~/.cache/hexsim``, sub-folder ``hydro``; one ``<key>.h5`` (our BEMIO layout, read back by
``bemio.read_database``) and one ``<key>.nc`` (capytaine's dataset) per entry. Files are written
to a temporary name and renamed, so a crash never leaves a half-written entry; each is sealed
with its content hash (``<file>.sha256``) and an entry that does not match it is recomputed.
No pickle.

The BEM solve itself (capytaine's dataset) is also kept per hull (:func:`hull_key`: the
multibody's wetted and lid panels, its DOFs' rotation centres, the solver settings): designs
that change only what the solve does not see (mass fractions, tower, a flap's dry height) share
it, and their databases are made from it without a solve (``hull-<key>.nc``).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from hexsim_common.cache import cache_dir as shared_cache_dir
from hexsim_common.cache import read_verified, write_sealed
from hydro_fmu.database import HydroDatabase

FORMAT_VERSION = "hexsim-hydro-db-1"


def cache_dir() -> Path:
    """The cache folder (created on demand)."""
    return shared_cache_dir("hydro")


def cache_key(design_toml: str, resolution: str, settings: dict) -> str:
    """Hex digest identifying one database request."""
    import capytaine

    payload = {
        "format": FORMAT_VERSION,
        "capytaine": capytaine.__version__,
        "design": design_toml,
        "resolution": resolution,
        "settings": settings,
    }
    text = json.dumps(payload, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def hull_key(multibody, reference_points, settings: dict) -> str:
    """Hex digest of what a BEM solve depends on: every panel (hull and lid) of ``multibody``,
    the bodies' reference points, the settings, the capytaine and format versions."""
    import capytaine
    import numpy as np

    h = hashlib.sha256()
    text = json.dumps({"format": FORMAT_VERSION, "capytaine": capytaine.__version__,
                       "settings": settings}, sort_keys=True, default=str)  # fmt: skip
    h.update(text.encode())
    meshes = [multibody.mesh] + ([multibody.lid_mesh] if multibody.lid_mesh is not None else [])
    for m in meshes:
        h.update(np.ascontiguousarray(m.vertices, dtype=float).tobytes())
        h.update(np.ascontiguousarray(m.faces, dtype=np.int64).tobytes())
    h.update(np.ascontiguousarray(reference_points, dtype=float).tobytes())
    h.update(" ".join(multibody.dofs).encode())
    return h.hexdigest()[:32]


def hull_path(key: str) -> Path:
    """The capytaine netCDF of the solve of hull ``key``."""
    return cache_dir() / f"hull-{key}.nc"


def load_hull(key: str):
    """capytaine's dataset of hull ``key`` (complex values merged), or None when absent or not
    matching its content hash."""
    from hydro_fmu.io.bemio import read_capytaine_netcdf

    return read_verified(hull_path(key), read_capytaine_netcdf)


def store_hull(key: str, dataset) -> Path:
    """Write capytaine's ``dataset`` of one solve as the entry of hull ``key``."""
    from hydro_fmu.io.bemio import write_capytaine_netcdf

    return write_sealed(hull_path(key), lambda tmp: write_capytaine_netcdf(dataset, tmp))


def entry_paths(key: str) -> tuple[Path, Path]:
    """(BEMIO .h5, capytaine .nc) paths of a cache entry."""
    d = cache_dir()
    return d / f"{key}.h5", d / f"{key}.nc"


def load(key: str) -> HydroDatabase | None:
    """The cached database for ``key``, or None when absent, unreadable or not matching its
    content hash (then with a warning)."""
    from hydro_fmu.io.bemio import read_database

    return read_verified(entry_paths(key)[0], read_database)


def store(key: str, db: HydroDatabase, dataset=None) -> Path:
    """Write ``db`` (and capytaine's ``dataset`` if given) under ``key``; returns the .h5 path."""
    from hydro_fmu.io.bemio import write_bemio_h5, write_capytaine_netcdf

    h5, nc = entry_paths(key)
    write_sealed(h5, lambda tmp: write_bemio_h5(db, tmp))
    if dataset is not None:
        write_sealed(nc, lambda tmp: write_capytaine_netcdf(dataset, tmp))
    return h5
