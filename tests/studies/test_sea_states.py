"""Sea states: k-means finds known clusters and weights; power density; CDIP-style reading."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from hexsim_common.errors import HexsimInputError
from orchestrator.studies.sea_states import (
    EXAMPLE_SEA_STATES,
    cluster_sea_states,
    example_sea_states,
    read_sea_state_table,
    read_wave_record,
    wave_power_density,
    write_example_sea_states,
)

# ten known sea states (Te [s], Hm0 [m]) and their occurrence counts
CENTRES = [
    (6, 1.5),
    (6, 4.5),
    (9, 1.5),
    (9, 4.5),
    (12, 1.5),
    (12, 4.5),
    (15, 1.5),
    (15, 4.5),
    (18, 1.5),
    (18, 4.5),
]
COUNTS = [900, 300, 1500, 600, 1200, 700, 800, 500, 300, 200]


def _synthetic_record(seed: int = 5):
    rng = np.random.default_rng(seed)
    te, hm0, truth = [], [], []
    for i, ((t, h), n) in enumerate(zip(CENTRES, COUNTS, strict=True)):
        te.append(t + 0.25 * rng.standard_normal(n))
        hm0.append(h + 0.12 * rng.standard_normal(n))
        truth.append(np.full(n, i))
    return np.concatenate(hm0), np.concatenate(te), np.concatenate(truth)


def test_power_density_of_the_representative_sea():
    # paper: Hm0 2.85 m, Te 10.04 s -> 40 kW/m; rho g^2/(64 pi) = 490.6 W/(m^2 s)
    assert wave_power_density(2.85, 10.04) == pytest.approx(40.0e3, rel=1e-3)
    assert wave_power_density(1.0, 1.0) == pytest.approx(1025 * 9.81**2 / (64 * np.pi))


def test_kmeans_finds_known_centroids_and_weights():
    hm0, te, truth = _synthetic_record()
    cl = cluster_sea_states(hm0, te, k=10, seed=0)
    t = cl.table
    assert list(t["label"]) == list("ABCDEFGHIJ")
    assert t["weight"].sum() == pytest.approx(1.0)
    total = sum(COUNTS)
    # each found state matches one true centre within 2 % and has its occurrence weight exactly
    for (te_e, h_e), n in zip(CENTRES, COUNTS, strict=True):
        j = int(np.argmin(((t["te_s"] - te_e) / 3) ** 2 + ((t["hm0_m"] - h_e) / 1.5) ** 2))
        assert t["te_s"].iloc[j] == pytest.approx(te_e, rel=0.02)
        assert t["hm0_m"].iloc[j] == pytest.approx(h_e, rel=0.02)
        assert t["weight"].iloc[j] == pytest.approx(n / total, abs=1e-9)
    assert len({(round(a), round(b)) for a, b in zip(t["te_s"], t["hm0_m"], strict=True)}) == 10
    # every record is assigned to the state of its own blob (blobs are > 10 std apart)
    for i in range(10):
        assert len(np.unique(cl.assignment[truth == i])) == 1
    # A..J by increasing period
    assert np.all(np.diff(t["te_s"]) >= 0)


def test_cdip_style_record_with_fill_values(tmp_path):
    p = tmp_path / "rec.csv"
    p.write_text(
        "YYYY,MM,DD,hh,mi,Hs,Te\n"
        "2008,01,01,00,00,2.5,9.0\n"
        "2008,01,01,00,30,999,9.0\n"  # fill value: dropped
        "2008,01,01,01,00,2.7,\n"  # missing: dropped
        "2008,01,01,01,30,3.0,10.0\n"
    )
    rec = read_wave_record(p)
    assert list(rec["hm0_m"]) == [2.5, 3.0] and list(rec["te_s"]) == [9.0, 10.0]
    assert rec["time"].iloc[1] == pd.Timestamp("2008-01-01 01:30")
    p.write_text("Hs,Tp\n2.0,10.0\n")
    with pytest.raises(HexsimInputError, match="no Te column"):
        read_wave_record(p)
    assert read_wave_record(p, te_over_tp=0.9)["te_s"].iloc[0] == pytest.approx(9.0)


def test_sea_state_table_given_directly(tmp_path):
    p = tmp_path / "ss.csv"
    p.write_text("hm0_m,te_s,weight\n2.85,10.04,3\n1.0,6.0,1\n")
    t = read_sea_state_table(p)
    assert list(t["weight"]) == [0.75, 0.25] and list(t["label"]) == ["A", "B"]
    assert t["power_kW_per_m"].iloc[0] == pytest.approx(40.0, rel=1e-3)
    p.write_text("hm0_m,te_s,weight\n-1,10,1\n")
    with pytest.raises(HexsimInputError, match="hm0_m"):
        read_sea_state_table(p)


def test_shipped_example_is_labelled_and_reproducible(tmp_path):
    head = EXAMPLE_SEA_STATES.read_text().splitlines()[0]
    assert "EXAMPLE" in head and "NOT a CDIP measurement" in head
    shipped = example_sea_states()
    assert len(shipped) == 10
    regenerated = write_example_sea_states(tmp_path / "ss.csv")
    np.testing.assert_allclose(regenerated["hm0_m"], shipped["hm0_m"], rtol=1e-5)
    np.testing.assert_allclose(regenerated["te_s"], shipped["te_s"], rtol=1e-5)
    # the example climate: weighted mean power density near the paper's 40 kW/m
    mean_p = float((shipped["weight"] * shipped["power_kW_per_m"]).sum())
    assert mean_p == pytest.approx(40.0, rel=0.05)
