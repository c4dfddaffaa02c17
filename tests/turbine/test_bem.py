"""BEM solver and the shipped tables against ROSCO's CCBlade tables and the NREL 5 MW report."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from turbine_fmu.aerodyn_io import read_aerodyn
from turbine_fmu.make_tables import NREL5MW_AERODYN, make_tables
from turbine_fmu.tables import DATA, DEFAULT_TABLES, RotorTables, read_tables

REF = tomllib.loads((DATA / "nrel5mw_reference.toml").read_text())


# ROSCO's CCBlade table of the NREL 5 MW, shipped as test data (Apache-2.0, see its README.md)
ROSCO_TABLE = Path(__file__).resolve().parents[1] / "data/rosco_nrel5mw/Cp_Ct_Cq.NREL5MW.txt"


def test_reads_aerodyn_rotor():
    blade, polars = read_aerodyn(NREL5MW_AERODYN)
    assert blade.span.size == 19 and len(polars) == 8
    assert blade.span[-1] == pytest.approx(61.5, abs=1e-3)
    assert np.degrees(blade.twist[0]) == pytest.approx(13.308)


def test_cp_max_against_report_and_rosco():
    t = RotorTables.from_file()
    cp, tsr, pitch = t.cp_max()
    # WT_Perf in TP-500-38060: 0.482 at TSR 7.55, pitch 0 (tilt/precone included there)
    assert cp == pytest.approx(REF["cp_max_wtperf"], rel=0.015)
    assert tsr == pytest.approx(7.55, abs=0.3)
    assert abs(np.degrees(pitch)) <= 1.0
    # ROSCO's CCBlade table (different discretisation): 0.466 at TSR 7.5
    assert cp == pytest.approx(REF["cp_max_ccblade"], rel=0.05)


def test_tables_close_to_rosco_ccblade():
    ref = read_tables(ROSCO_TABLE)
    ours = RotorTables.from_file()
    diff_cp, diff_ct = [], []
    for i, lam in enumerate(ref.tsr):
        for j, b in enumerate(ref.pitch):
            cp, ct = ours.lookup(lam, b)
            if ref.cp[i, j] > 0.1:  # the operating range
                diff_cp.append(cp - ref.cp[i, j])
                diff_ct.append(ct - ref.ct[i, j])
    # rms differences over the operating range: Cp within 0.015, Ct within 0.015
    assert np.sqrt(np.mean(np.square(diff_cp))) < 0.015
    assert np.sqrt(np.mean(np.square(diff_ct))) < 0.015


def test_shipped_tables_are_what_the_solver_makes(tmp_path):
    fresh = make_tables()
    shipped = read_tables(DEFAULT_TABLES)
    np.testing.assert_allclose(fresh.cp, shipped.cp, atol=2e-6)
    np.testing.assert_allclose(fresh.ct, shipped.ct, atol=2e-6)
