"""The one error type for bad input, and small validators that raise it.

Every message names the offending input and says what is wrong with it, so the CLI, the Python
API and the FMUs (which log it and return an FMI error status) can show it as it is.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any


class HexsimInputError(ValueError):
    """Bad input: a parameter, file or signal that cannot be used as given.

    ``field`` names the input (a design field, FMU variable, scenario key or file path);
    ``problem`` says what is wrong with it.
    """

    def __init__(self, field: str, problem: str):
        self.field = field
        self.problem = problem
        super().__init__(f"{field}: {problem}")


class HexsimInputErrors(HexsimInputError):
    """Several problems found at once (e.g. every problem of a scenario file), listed together."""

    def __init__(self, errors: Iterable[HexsimInputError], context: str = "input"):
        self.errors = list(errors)
        lines = "\n".join(f"  - {e}" for e in self.errors)
        super().__init__(context, f"{len(self.errors)} problem(s):\n{lines}")


def check_finite(name: str, value: Any) -> float:
    """Return ``value`` as float, or raise if it is not a finite number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise HexsimInputError(name, f"must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise HexsimInputError(name, f"must be finite, got {x}")
    return x


def check_positive(name: str, value: Any, allow_zero: bool = False) -> float:
    """Return ``value`` as float, or raise if it is not finite and > 0 (>= 0 with allow_zero)."""
    x = check_finite(name, value)
    if x < 0 or (x == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise HexsimInputError(name, f"must be {bound}, got {x}")
    return x


def check_range(name: str, value: Any, lo: float, hi: float) -> float:
    """Return ``value`` as float, or raise if it is outside [lo, hi]."""
    x = check_finite(name, value)
    if not lo <= x <= hi:
        raise HexsimInputError(name, f"must be within [{lo}, {hi}], got {x}")
    return x


def check_finite_named(names: Iterable[str], values: Iterable[float]) -> None:
    """Raise naming the first of ``names`` whose value in ``values`` is NaN or infinite (an FMU's
    inputs, checked after their sum came out non-finite)."""
    for name, v in zip(names, values, strict=True):
        if not math.isfinite(v):
            raise HexsimInputError(name, f"must be finite, got {v}")


def check_finite_array(name: str, values: Iterable[float]) -> None:
    """Raise if any element of ``values`` is NaN or infinite, naming its index."""
    for i, v in enumerate(values):
        if not math.isfinite(float(v)):
            raise HexsimInputError(f"{name}[{i}]", f"must be finite, got {v}")
