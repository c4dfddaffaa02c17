"""Viscous drag as one pluggable linearised term: Borgman's stochastic linearisation.

A drag term has rows (strip directions) with coefficient c_r = 1/2 rho Cd A, the map G (rows x 9)
from generalised velocity to the strip's velocity along its direction, and W(w) (rows x nw) the
undisturbed wave particle velocity per unit wave amplitude. With s = W a - G u the relative
velocity and sigma_r its standard deviation, c |s| s ~ c sqrt(8/pi) sigma s, so

    B_drag = G^T diag(c k) G,   F_drag(w) = G^T diag(c k) W(w),   k = sqrt(8/pi) sigma

iterated with the response until sigma settles (as RAFT). The member/strip definition is the
hydro FMU's (``hydro_fmu.timedomain.morison``, when that module is present); without it drag is
zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]
BORGMAN = math.sqrt(8.0 / math.pi)


@dataclass
class DragTerm:
    """Linearisable quadratic drag (see the module docstring)."""

    G: Array  # (m, 9)
    coeff: Array  # (m,)
    W: CArray  # (m, nw) wave velocity per unit amplitude at the model's frequencies
    n_pairs: int = 0  # leading cylinder pairs: rows 2k, 2k+1 share one |s_perp|

    def gain(self, sigma: Array) -> Array:
        """c k per row for the relative-velocity std ``sigma`` (pairs: over the pair)."""
        v = np.asarray(sigma, dtype=float).copy()
        n2 = 2 * self.n_pairs
        if n2:
            pair = v[:n2].reshape(-1, 2)
            v[:n2] = np.repeat(np.sqrt(pair[:, 0] ** 2 + pair[:, 1] ** 2), 2)
        return self.coeff * BORGMAN * v

    def damping(self, sigma: Array) -> Array:
        """(9, 9) equivalent linear damping."""
        return self.G.T @ (self.gain(sigma)[:, None] * self.G)

    def excitation(self, sigma: Array) -> CArray:
        """(nw, 9) drag excitation per unit wave amplitude."""
        return (self.G.T @ (self.gain(sigma)[:, None] * self.W)).T

    def sigma(self, omega: Array, x_wave: CArray, w_wave: Array, x_other: list) -> Array:
        """Relative-velocity std per row from the responses: waves (per unit amplitude, with
        variance weights) and other sources [(response (nw, 9), weights (nw,))]."""
        miw = -1j * omega
        var = np.zeros(len(self.coeff))
        for k, (x, w) in enumerate([(x_wave, w_wave)] + list(x_other)):
            v = np.ascontiguousarray((miw[:, None] * x).T)  # (9, nw) body velocities
            s = (self.G @ v.view(float)).view(complex)  # real G: re and im parts apart
            if k == 0:
                s = self.W - s  # the waves' relative velocity
            var += (s.real**2 + s.imag**2) @ w
        return np.sqrt(var)


def morison_term(db, omega: Array, heading: float) -> DragTerm | None:
    """The hydro FMU's own Morison drag of the database's design (``hydro_fmu.timedomain.assemble.
    morison_drag``: the same strips, coefficients and wave kinematics) as a :class:`DragTerm`,
    or None when this version of the hydro FMU has no Morison drag (or the database no design)."""
    try:
        from hydro_fmu.timedomain import morison
        from hydro_fmu.timedomain.assemble import morison_drag
    except ImportError:
        return None
    drag = morison_drag(db)
    if drag is None:
        return None
    W = morison.wave_velocity_matrix(drag.strips, omega, np.ones(len(omega), complex), heading)
    return DragTerm(np.asarray(drag.G), np.asarray(drag.c), W, drag.strips.n_pairs)
