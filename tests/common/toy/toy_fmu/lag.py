"""First-order lag, the physics of the toy FMU used to test the builder."""

import math

from hexsim_common.errors import HexsimInputError


def lag_step(x: float, u: float, tau: float, dt: float) -> float:
    """Exact step of dx/dt = (u - x) / tau over dt."""
    if not math.isfinite(u):
        raise HexsimInputError("u", f"must be finite, got {u}")
    return u + (x - u) * math.exp(-dt / tau)
