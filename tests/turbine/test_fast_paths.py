"""The vectorised and inlined fast paths give the same numbers as the plain scalar versions."""

import numpy as np


def test_lookup_many_is_bit_identical_to_lookup(tables):
    rng = np.random.default_rng(0)
    tsr = rng.uniform(tables.grid_tsr[0] - 2, tables.grid_tsr[-1] + 2, 9000)
    pitch = rng.uniform(tables.grid_pitch[0] - 0.1, tables.grid_pitch[-1] + 0.1, 9000)
    tsr[:40] = tables.grid_tsr[rng.integers(0, tables.ntsr, 40)]  # on grid nodes and edges
    pitch[:40] = tables.grid_pitch[rng.integers(0, tables.np_, 40)]
    tsr[40], pitch[40] = tables.grid_tsr[-1], tables.grid_pitch[-1]
    cp, ct = tables.lookup_many(tsr, pitch)
    ref = np.array([tables.lookup(a, b) for a, b in zip(tsr, pitch, strict=True)])
    assert np.array_equal(cp, ref[:, 0]) and np.array_equal(ct, ref[:, 1])
    # broadcasting: a TSR column against a pitch row
    cp2, ct2 = tables.lookup_many(tsr[:50, None], pitch[None, :70])
    assert cp2.shape == (50, 70)
    ref2 = [[tables.lookup(a, b)[1] for b in pitch[:70]] for a in tsr[:50]]
    assert np.array_equal(ct2, np.array(ref2))
