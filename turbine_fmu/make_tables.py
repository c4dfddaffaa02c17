"""Regenerate the rotor performance tables from an AeroDyn v15 rotor with the BEM solver.

python -m turbine_fmu.make_tables                 # the shipped NREL 5 MW tables
python -m turbine_fmu.make_tables --aerodyn my_AeroDyn15.dat --hub-radius 1.5 --out my.txt
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from turbine_fmu.aerodyn_io import read_aerodyn
from turbine_fmu.bem import Rotor, solve
from turbine_fmu.tables import DATA, DEFAULT_TABLES, PerformanceTables, write_tables

NREL5MW_AERODYN = DATA / "nrel5mw" / "NRELOffshrBsline5MW_Onshore_AeroDyn15.dat"
TSR_GRID = np.arange(1.0, 16.0001, 0.25)
PITCH_GRID_DEG = np.arange(-5.0, 35.0001, 0.5)


def make_tables(
    aerodyn: str | Path = NREL5MW_AERODYN,
    hub_radius: float = 1.5,
    precone_deg: float = 2.5,
    rho: float = 1.225,
    tsr: np.ndarray = TSR_GRID,
    pitch_deg: np.ndarray = PITCH_GRID_DEG,
) -> PerformanceTables:
    """Solve the BEM on the grid and return the tables."""
    blade, polars = read_aerodyn(aerodyn)
    rotor = Rotor.from_blade(blade, polars, hub_radius, precone=np.radians(precone_deg), rho=rho)
    out = solve(rotor, np.asarray(tsr, float), np.radians(pitch_deg))
    return PerformanceTables(out["tsr"], out["pitch"], out["cp"], out["ct"], out["cq"])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m turbine_fmu.make_tables", description=__doc__)
    p.add_argument("--aerodyn", default=str(NREL5MW_AERODYN), help="AeroDyn v15 main file")
    p.add_argument("--hub-radius", type=float, default=1.5, help="hub radius [m]")
    p.add_argument("--precone", type=float, default=2.5, help="precone [deg]")
    p.add_argument("--rho", type=float, default=1.225, help="air density [kg/m3]")
    p.add_argument("--out", default=str(DEFAULT_TABLES), help="output Cp_Ct_Cq text file")
    a = p.parse_args(argv)
    t0 = time.perf_counter()
    t = make_tables(a.aerodyn, a.hub_radius, a.precone, a.rho)
    write_tables(a.out, t)
    i, j = np.unravel_index(np.argmax(t.cp), t.cp.shape)
    print(
        f"wrote {a.out}: {t.tsr.size} TSR x {t.pitch.size} pitch in {time.perf_counter() - t0:.2f}"
        f" s; Cp_max {t.cp[i, j]:.4f} at TSR {t.tsr[i]:.2f}, pitch {np.degrees(t.pitch[j]):.1f} deg"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
