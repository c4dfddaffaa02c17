"""Shared fixtures: a small table of the calibrated hexagon over a small box (fast to build)."""

import math

import pytest

from mooring_fmu.lines import calibrated_hexagon_spec
from mooring_fmu.table import GridSpec, generate_table, save_table

SMALL_GRID = GridSpec(
    half_range=(10.0, 10.0, 3.0, math.radians(5), math.radians(5), math.radians(6)),
    counts=(7, 7, 3, 3, 3, 3),
    horizontal_power=1.0,  # uniform: over this small box the edges curve most
)


@pytest.fixture(scope="session")
def hex_spec():
    return calibrated_hexagon_spec()


@pytest.fixture(scope="session")
def small_table(hex_spec):
    return generate_table(hex_spec, SMALL_GRID, workers=1)


@pytest.fixture(scope="session")
def small_table_file(small_table, tmp_path_factory):
    return save_table(small_table, tmp_path_factory.mktemp("moor") / "small.h5")
