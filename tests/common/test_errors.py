import math

import pytest

from hexsim_common.errors import (
    HexsimInputError,
    HexsimInputErrors,
    check_finite,
    check_finite_array,
    check_positive,
    check_range,
)


@pytest.mark.parametrize("bad", [math.nan, math.inf, "abc", None])
def test_check_finite_names_the_input(bad):
    with pytest.raises(HexsimInputError, match="^wave_height: must be"):
        check_finite("wave_height", bad)


def test_positive_and_range():
    assert check_positive("T", "3.5") == 3.5
    assert check_positive("H", 0, allow_zero=True) == 0
    with pytest.raises(HexsimInputError, match="wave_period: must be > 0, got 0"):
        check_positive("wave_period", 0)
    with pytest.raises(HexsimInputError, match=r"fraction: must be within \[0, 1\]"):
        check_range("fraction", 1.2, 0, 1)
    with pytest.raises(HexsimInputError, match=r"pose\[3\]: must be finite"):
        check_finite_array("pose", [0, 0, 0, math.nan])


def test_errors_listed_together():
    err = HexsimInputErrors([HexsimInputError("a", "x"), HexsimInputError("b", "y")], "scenario")
    assert "2 problem(s)" in str(err) and "a: x" in str(err) and "b: y" in str(err)
    assert isinstance(err, ValueError)
