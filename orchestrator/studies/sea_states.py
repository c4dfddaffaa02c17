"""Sea states of a site: half-hourly Hm0/Te records clustered with k-means, or a given table.

- :func:`read_wave_record` reads a CDIP-style CSV of half-hourly records (Hm0 [m], Te [s], and a
  time stamp if there is one; CDIP's ``YYYY,MM,DD,hh,mm`` columns are understood, as are the
  common names ``Hs``/``waveHs``/``Hm0`` and ``Te``/``waveTe``; a record with only a peak period
  needs ``te_over_tp`` — 0.9 is the IEC TS 62600-101 factor for an unknown spectrum).
- :func:`cluster_sea_states` groups the records into k sea states (k = 10 as in the paper) with
  k-means on standardised (Te, Hm0): scikit-learn's ``KMeans`` when installed, otherwise
  ``scipy.cluster.vq.kmeans2`` (k-means++ start) with a fixed seed and several restarts, keeping
  the lowest within-cluster sum of squares. Each sea state is the mean of its members with its
  occurrence weight (fraction of records); states are labelled A, B, ... by increasing Te.
- :func:`wave_power_density` P = ρ g² / (64π) · Hm0² · Te (deep water) [W/m].

No real CDIP record is available offline, so the project ships an EXAMPLE (synthetic) record
generator, :func:`example_record`, and the sea states clustered from it
(``data/EXAMPLE_sea_states.csv``). They are labelled EXAMPLE everywhere: they are not site data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from hexsim_common.constants import RHO_WATER, G
from hexsim_common.errors import HexsimInputError

DATA = Path(__file__).with_name("data")
EXAMPLE_SEA_STATES = DATA / "EXAMPLE_sea_states.csv"
EXAMPLE_NOTE = (
    "EXAMPLE data: synthetic half-hourly record (orchestrator.studies.sea_states.example_record, "
    "seed 139), NOT a CDIP measurement; Oregon-like climate scaled to a 40 kW/m mean power density"
)
_HM0_NAMES = ("hm0", "hm0_m", "hs", "wavehs", "swh", "hm0[m]")
_TE_NAMES = ("te", "te_s", "wavete", "energy_period", "te[s]")
_TP_NAMES = ("tp", "tp_s", "wavetp", "dpd")
_MISSING = (-999.0, -99.0, 99.0, 999.0, 9999.0)


def wave_power_density(hm0: np.ndarray | float, te: np.ndarray | float) -> np.ndarray | float:
    """Deep-water wave power per metre of crest, ρ g² Hm0² Te / (64π) [W/m]."""
    return RHO_WATER * G**2 / (64.0 * math.pi) * np.asarray(hm0) ** 2 * np.asarray(te)


def _find(columns: dict[str, str], names: tuple[str, ...]) -> str | None:
    for n in names:
        if n in columns:
            return columns[n]
    return None


def read_wave_record(path: str | Path, te_over_tp: float | None = None) -> pd.DataFrame:
    """Half-hourly records as a DataFrame with ``hm0_m``, ``te_s`` (and ``time`` if given).

    Rows with missing values (NaN or CDIP/NDBC fill values such as 999) are dropped.
    """
    path = Path(path)
    if not path.exists():
        raise HexsimInputError(str(path), "wave record file not found")
    raw = pd.read_csv(path, comment="#", skipinitialspace=True)
    cols = {c.strip().lower().replace(" ", ""): c for c in raw.columns}
    hcol = _find(cols, _HM0_NAMES)
    tcol = _find(cols, _TE_NAMES)
    if hcol is None:
        raise HexsimInputError(str(path), f"no Hm0 column (one of {', '.join(_HM0_NAMES)})")
    out = pd.DataFrame({"hm0_m": pd.to_numeric(raw[hcol], errors="coerce")})
    if tcol is not None:
        out["te_s"] = pd.to_numeric(raw[tcol], errors="coerce")
    else:
        pcol = _find(cols, _TP_NAMES)
        if pcol is None or te_over_tp is None:
            raise HexsimInputError(
                str(path), "no Te column; give a Te column, or a Tp column and te_over_tp (0.9)"
            )
        out["te_s"] = te_over_tp * pd.to_numeric(raw[pcol], errors="coerce")
    if all(c in cols for c in ("yyyy", "mm", "dd", "hh")):
        parts = {k: raw[cols[k]] for k in ("yyyy", "mm", "dd", "hh")}
        minute = raw[cols["mi"]] if "mi" in cols else 0
        out["time"] = pd.to_datetime(
            dict(
                year=parts["yyyy"],
                month=parts["mm"],
                day=parts["dd"],
                hour=parts["hh"],
                minute=minute,
            )
        )
    elif "time" in cols:
        out["time"] = pd.to_datetime(raw[cols["time"]])
    bad = out[["hm0_m", "te_s"]].isna().any(axis=1)
    for v in _MISSING:
        bad |= np.isclose(out["hm0_m"], v) | np.isclose(out["te_s"], v)
    bad |= (out["hm0_m"] <= 0) | (out["te_s"] <= 0)
    out = out[~bad].reset_index(drop=True)
    if len(out) == 0:
        raise HexsimInputError(str(path), "no valid Hm0/Te records")
    return out


@dataclass(frozen=True)
class Clustering:
    """Result of :func:`cluster_sea_states`: the sea-state table and each record's state index."""

    table: pd.DataFrame  # label, hm0_m, te_s, weight, count, power_kW_per_m
    assignment: np.ndarray  # index into table rows, one per record
    method: str


def _kmeans(x: np.ndarray, k: int, seed: int, restarts: int) -> tuple[np.ndarray, str]:
    try:
        from sklearn.cluster import KMeans

        km = KMeans(n_clusters=k, n_init=restarts, random_state=seed).fit(x)
        return km.labels_, f"sklearn KMeans(n_init={restarts}, random_state={seed})"
    except ImportError:
        pass
    import warnings

    from scipy.cluster.vq import kmeans2

    rng = np.random.default_rng(seed)
    best, best_sse = None, np.inf
    for _ in range(restarts):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cent, lab = kmeans2(x, k, iter=100, minit="++", seed=rng)
        if len(np.unique(lab)) < k:
            continue
        sse = float(((x - cent[lab]) ** 2).sum())
        if sse < best_sse - 1e-12:
            best, best_sse = lab, sse
    if best is None:
        raise HexsimInputError("k", f"k-means could not form {k} non-empty clusters")
    return best, f"scipy kmeans2(minit='++', seed={seed}, {restarts} restarts, best SSE)"


def cluster_sea_states(
    hm0: np.ndarray, te: np.ndarray, k: int = 10, seed: int = 0, restarts: int = 10
) -> Clustering:
    """k-means sea states of records (Hm0 [m], Te [s]) on standardised features."""
    hm0 = np.asarray(hm0, dtype=float)
    te = np.asarray(te, dtype=float)
    if hm0.shape != te.shape or hm0.ndim != 1:
        raise HexsimInputError("records", "Hm0 and Te must be 1-D arrays of the same length")
    if len(hm0) < k:
        raise HexsimInputError("records", f"need at least k={k} records, got {len(hm0)}")
    if not (np.all(np.isfinite(hm0)) and np.all(np.isfinite(te))):
        raise HexsimInputError("records", "Hm0 and Te must be finite")
    x = np.column_stack([te, hm0])
    scale = x.std(axis=0)
    scale[scale == 0] = 1.0
    z = (x - x.mean(axis=0)) / scale
    labels, method = _kmeans(z, k, seed, restarts)
    rows = []
    for j in range(k):
        m = labels == j
        rows.append((j, hm0[m].mean(), te[m].mean(), int(m.sum())))
    rows.sort(key=lambda r: (r[2], r[1]))  # A, B, ... by increasing Te
    remap = np.empty(k, dtype=int)
    for new, r in enumerate(rows):
        remap[r[0]] = new
    table = pd.DataFrame(
        {
            "label": [chr(ord("A") + i) for i in range(k)],
            "hm0_m": [r[1] for r in rows],
            "te_s": [r[2] for r in rows],
            "count": [r[3] for r in rows],
        }
    )
    table["weight"] = table["count"] / len(hm0)
    table["power_kW_per_m"] = wave_power_density(table["hm0_m"], table["te_s"]) / 1e3
    return Clustering(table=table, assignment=remap[labels], method=method)


def read_sea_state_table(path: str | Path) -> pd.DataFrame:
    """Sea states given directly: CSV with ``hm0_m``, ``te_s``, ``weight`` (label optional).

    Weights are normalised to sum to one; the wave power density column is (re)computed.
    """
    path = Path(path)
    if not path.exists():
        raise HexsimInputError(str(path), "sea-state table not found")
    t = pd.read_csv(path, comment="#", skipinitialspace=True)
    for col in ("hm0_m", "te_s", "weight"):
        if col not in t.columns:
            raise HexsimInputError(str(path), f"missing column {col!r}")
        t[col] = pd.to_numeric(t[col], errors="raise")
    for col in ("hm0_m", "te_s"):
        if not (t[col] > 0).all():
            raise HexsimInputError(f"{path}:{col}", "must be > 0 in every row")
    if (t["weight"] < 0).any() or t["weight"].sum() <= 0:
        raise HexsimInputError(f"{path}:weight", "must be >= 0 with a positive sum")
    if "label" not in t.columns:
        t["label"] = [chr(ord("A") + i) for i in range(len(t))]
    t["weight"] = t["weight"] / t["weight"].sum()
    t["power_kW_per_m"] = wave_power_density(t["hm0_m"], t["te_s"]) / 1e3
    return t.reset_index(drop=True)


def example_record(years: int = 4, seed: int = 139, mean_power_kw_per_m: float = 40.0):
    """EXAMPLE synthetic half-hourly Hm0/Te record with an Oregon-like climate (NOT site data).

    Process (seeded ``numpy.random.default_rng(seed)``, from 2008-01-01, every 30 min):

    - ln Hm0 = ln 2.2 + 0.35·cos(2π(d − 15)/365.25) + a(t): winter-peaked seasonal mean (d = day
      of year) plus an AR(1) anomaly a with 36-h correlation time and 0.38 standard deviation;
    - ln Te = ln 8.5 + 0.35·(ln Hm0 − ln 2.2) + 0.10·cos(2π(d − 15)/365.25) + b(t): period growing
      with height (swell in winter), b an AR(1) anomaly with 24-h correlation time and 0.13 std;
    - Hm0 clipped to 0.3..12 m and Te to 3.5..20 s; then Hm0 scaled by one factor so the record's
      mean power density is ``mean_power_kw_per_m`` (the paper's site figure, 40 kW/m).
    """
    rng = np.random.default_rng(seed)
    n = int(years * 365.25 * 48)
    dt_h = 0.5
    time = pd.date_range("2008-01-01", periods=n, freq="30min")
    doy = time.dayofyear.to_numpy(dtype=float)
    season = np.cos(2 * np.pi * (doy - 15.0) / 365.25)

    def ar1(tau_h: float, std: float) -> np.ndarray:
        phi = math.exp(-dt_h / tau_h)
        e = rng.standard_normal(n) * std * math.sqrt(1 - phi**2)
        out = np.empty(n)
        out[0] = rng.standard_normal() * std
        for i in range(1, n):
            out[i] = phi * out[i - 1] + e[i]
        return out

    ln_h = math.log(2.2) + 0.35 * season + ar1(36.0, 0.38)
    ln_t = math.log(8.5) + 0.35 * (ln_h - math.log(2.2)) + 0.10 * season + ar1(24.0, 0.13)
    hm0 = np.clip(np.exp(ln_h), 0.3, 12.0)
    te = np.clip(np.exp(ln_t), 3.5, 20.0)
    hm0 *= math.sqrt(mean_power_kw_per_m * 1e3 / float(np.mean(wave_power_density(hm0, te))))
    return pd.DataFrame({"time": time, "hm0_m": hm0, "te_s": te})


def write_example_record(path: str | Path, years: int = 4) -> Path:
    """Write the EXAMPLE record as CDIP-style CSV (YYYY,MM,DD,hh,mi,Hm0,Te), labelled EXAMPLE."""
    rec = example_record(years)
    t = rec["time"].dt
    table = pd.DataFrame(
        {
            "YYYY": t.year,
            "MM": t.month,
            "DD": t.day,
            "hh": t.hour,
            "mi": t.minute,
            "Hm0": rec["hm0_m"].round(3),
            "Te": rec["te_s"].round(3),
        }
    )
    path = Path(path)
    with path.open("w") as f:
        f.write(f"# {EXAMPLE_NOTE}\n")
        table.to_csv(f, index=False)
    return path


def example_sea_states() -> pd.DataFrame:
    """The shipped EXAMPLE sea states (k = 10 from :func:`example_record`)."""
    return read_sea_state_table(EXAMPLE_SEA_STATES)


def write_example_sea_states(path: str | Path = EXAMPLE_SEA_STATES) -> pd.DataFrame:
    """Regenerate ``data/EXAMPLE_sea_states.csv`` from the EXAMPLE record (k = 10, seed 0)."""
    rec = example_record()
    cl = cluster_sea_states(rec["hm0_m"].to_numpy(), rec["te_s"].to_numpy(), k=10, seed=0)
    t = cl.table.copy()
    mean_p = float((t["weight"] * t["power_kW_per_m"]).sum())
    with Path(path).open("w") as f:
        f.write(f"# {EXAMPLE_NOTE}\n")
        f.write(
            f"# k-means: {cl.method}, {len(rec)} records; weighted mean of the states' "
            f"power density {mean_p:.1f} kW/m (record mean 40.0 kW/m)\n"
        )
        t[["label", "hm0_m", "te_s", "weight", "count", "power_kW_per_m"]].round(6).to_csv(
            f, index=False
        )
    return t


if __name__ == "__main__":  # python -m orchestrator.studies.sea_states  (regenerates the table)
    print(write_example_sea_states())
