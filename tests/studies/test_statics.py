"""Static flap-pitch equilibrium: at rest upright; small angles agree with the linear stiffness."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.studies.statics import flap_held_equilibrium, models


def test_upright_is_the_rest_position():
    r = flap_held_equilibrium(0.0, free_flaps=False)
    assert abs(r["pitch_deg"]) < 1e-6 and abs(r["heave_m"]) < 1e-4 and abs(r["surge_m"]) < 1e-4


@pytest.mark.parametrize("free", [False, True])
def test_small_flap_angle_matches_linear_stiffness(free):
    """Reference: C_hs (hydro_fmu.linear_stiffness) + mooring stiffness K (MoorPy), solved."""
    from mooring_fmu.lines import stiffness_matrix

    _, _, model, _, spec = models(None)
    idx = [0, 2, 4, 7, 8] if free else [0, 2, 4]
    K = np.zeros((9, 9))
    K += model.linear_stiffness()
    K[:6, :6] += stiffness_matrix(spec)
    th = math.radians(2.0)
    u = np.linalg.solve(K[np.ix_(idx, idx)], -K[idx, 6] * th)
    plus = flap_held_equilibrium(th, free_flaps=free)
    minus = flap_held_equilibrium(-th, free_flaps=free)
    # the odd (linear) part of the response: the quadratic term of the nonlinear hydrostatics
    # cancels in (r(+th) - r(-th)) / 2; measured within 0.1 %, tolerance 0.5 %
    odd = (plus["pitch_deg"] - minus["pitch_deg"]) / 2
    assert odd == pytest.approx(math.degrees(u[2]), rel=5e-3)
    assert (plus["surge_m"] - minus["surge_m"]) / 2 == pytest.approx(u[0], rel=5e-3)
    # flap 1 toward its outside (negative) pitches the platform bow-up (positive), as the paper
    assert minus["pitch_deg"] > 0 > plus["pitch_deg"]
