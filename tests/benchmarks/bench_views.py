"""Cost of looking at a run: load, plot (with PSD), export to .outb/.out/.csv, read back, compare.

    python tests/benchmarks/bench_views.py [RESULT.h5]

Without a file, a 600-s result at h = 0.02 s with the 56 channels of a baseline run is made
(sines; the cost depends on the size, not the values). Figures (seconds, file sizes, and the
ratio to loading the HDF5) go to stdout.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from orchestrator.compare import compare_frames  # noqa: E402
from orchestrator.openfast import CHANNELS, read_openfast, write_openfast  # noqa: E402
from orchestrator.plots import plot_result, save_figure  # noqa: E402
from orchestrator.results import ResultWriter, export_csv, load_results  # noqa: E402


def synthetic(path: Path, duration: float = 600.0, step: float = 0.02, n_extra: int = 27) -> Path:
    names = list(CHANNELS) + [f"hydro.extra{i}" for i in range(n_extra)]
    t = np.arange(0.0, duration + step / 2, step)
    w = ResultWriter(path, names, dict.fromkeys(names, "m"), {}, {"scenario_name": "bench"})
    freq = np.linspace(0.05, 0.5, len(names))
    for k in range(t.size):
        w.append([t[k], *np.sin(2 * np.pi * freq * t[k])])
    w.close(True)
    return path


def timed(label: str, fn, ref: float | None = None):
    t0 = time.perf_counter()
    out = fn()
    dt = time.perf_counter() - t0
    ratio = f"  ({dt / ref:.1f}x the HDF5 load)" if ref else ""
    print(f"{label:34s} {dt:7.3f} s{ratio}")
    return out, dt


def main() -> None:
    tmp = Path(tempfile.mkdtemp(prefix="hexsim-bench-views-"))
    src = Path(sys.argv[1]) if len(sys.argv) > 1 else synthetic(tmp / "bench.h5")
    df, t_load = timed("load_results (HDF5)", lambda: load_results(src))
    print(f"  {len(df)} rows x {len(df.columns)} channels, {src.stat().st_size / 1e6:.1f} MB")
    timed("plot default panels -> PNG", lambda: save_figure(plot_result(df), tmp / "a.png"), t_load)
    psd_png = tmp / "b.png"
    timed(
        "plot with PSD -> PNG", lambda: save_figure(plot_result(df, with_psd=True), psd_png), t_load
    )
    for ext in (".outb", ".out"):
        path, _ = timed(f"export {ext}", lambda e=ext: write_openfast(df, tmp / f"r{e}"), t_load)
        print(f"  {path.stat().st_size / 1e6:.1f} MB")
        timed(f"read_openfast {ext}", lambda p=path: read_openfast(p), t_load)
    timed("export .csv", lambda: export_csv(src, tmp / "r.csv"), t_load)
    timed("compare with itself", lambda: compare_frames([df, df]), t_load)


if __name__ == "__main__":
    main()
