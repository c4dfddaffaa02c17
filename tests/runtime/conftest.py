"""The three FMUs and the SSP system, built once per test session for tests/runtime."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def built(tmp_path_factory) -> Path:
    """A folder with hydro.fmu, turbine.fmu, mooring.fmu and hexplatform.ssp."""
    from orchestrator.hexplatform import build_all

    d = tmp_path_factory.mktemp("fmus")
    build_all(d)
    return d


@pytest.fixture(scope="session")
def ssp(built) -> Path:
    return built / "hexplatform.ssp"


@pytest.fixture(scope="session")
def fmus(built) -> dict[str, Path]:
    return {n: built / f"{n}.fmu" for n in ("hydro", "turbine", "mooring")}
