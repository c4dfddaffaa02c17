"""Every test gets its kind (independent / regression / smoke) from tests/kinds.toml or its own
marker; the run's header counts them (``python -m pytest --collect-only -q -m ''`` recounts)."""

import tomllib
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
KINDS = ("independent", "regression", "smoke")
TABLE: dict[str, str] = tomllib.loads((TESTS / "kinds.toml").read_text())


def _kind(item: pytest.Item) -> str | None:
    for kind in KINDS:
        if item.get_closest_marker(kind) is not None:
            return kind
    try:
        path = Path(item.path).resolve().relative_to(TESTS).as_posix()
    except ValueError:
        return None
    name = getattr(item, "originalname", None) or item.name
    return TABLE.get(f"{path}::{name}") or TABLE.get(path)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        kind = _kind(item)
        if kind is not None and item.get_closest_marker(kind) is None:
            item.add_marker(kind)


def pytest_report_collectionfinish(config: pytest.Config, items: list[pytest.Item]) -> str:
    counts = dict.fromkeys((*KINDS, "unclassified"), 0)
    for item in items:
        counts[_kind(item) or "unclassified"] += 1
    return "test kinds: " + ", ".join(f"{n} {k}" for k, n in counts.items())
