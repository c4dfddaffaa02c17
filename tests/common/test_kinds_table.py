"""tests/kinds.toml names only tests that exist, with a known kind (a renamed test would
otherwise silently fall back to its file's kind)."""

import re

import pytest

from tests.conftest import KINDS, TABLE, TESTS

pytestmark = pytest.mark.regression


def test_every_entry_names_an_existing_test_and_a_kind():
    for key, kind in TABLE.items():
        path, _, name = key.partition("::")
        assert kind in KINDS, key
        assert (TESTS / path).is_file(), key
        if name:
            assert re.search(rf"^def {name}\(", (TESTS / path).read_text(), re.M), key
