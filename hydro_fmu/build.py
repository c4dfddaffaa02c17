"""Build the hydro FMU (``hexsim build-fmus`` calls :func:`build_hydro_fmu`)."""

from __future__ import annotations

from pathlib import Path

REQUIREMENTS = ["numpy", "scipy", "h5py"]


def build_hydro_fmu(
    dest: str | Path = "fmus/hydro.fmu", database: str | Path | None = None
) -> Path:
    """Build ``fmus/hydro.fmu`` with ``database`` (default: the shipped baseline) as its
    resource ``baseline_hydro.h5``."""
    from hydro_fmu.bemio import BASELINE_FILE
    from orchestrator.fmu_build import build_fmu

    db = Path(database) if database is not None else BASELINE_FILE
    if not db.is_file():
        raise FileNotFoundError(f"hydro database not found: {db} (run `hexsim hydro-db`)")
    return build_fmu(
        "hydro_fmu",
        "hydro_slave",
        dest,
        requirements=REQUIREMENTS,
        resources={"baseline_hydro.h5": db},
    )


build = build_hydro_fmu
