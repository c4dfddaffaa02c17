"""Shared fixtures: the shipped tables, the NREL 5 MW reference figures (copied with sources)."""

import pytest

from turbine_fmu.tables import RotorTables


@pytest.fixture(scope="session")
def tables():
    return RotorTables.from_file()
