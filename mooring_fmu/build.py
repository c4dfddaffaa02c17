"""Build ``mooring.fmu`` from this package (bundled under a private name by the project builder)."""

from __future__ import annotations

from pathlib import Path

from mooring_fmu.table import DEFAULT_TABLE

REQUIREMENTS = ("numpy", "scipy", "h5py")


def build_mooring_fmu(
    dest: str | Path = "fmus/mooring.fmu", table: str | Path | None = None
) -> Path:
    """Build the mooring FMU at ``dest``.

    The package data (with the default table) travels inside the FMU; ``table`` (hexsim HDF5)
    replaces the default by a copy in the FMU's resources folder, which the slave reads first.
    """
    from orchestrator.fmu_build import build_fmu

    resources = {DEFAULT_TABLE.name: Path(table)} if table is not None else None
    return build_fmu("mooring_fmu", "mooring_slave", dest, REQUIREMENTS, resources)
