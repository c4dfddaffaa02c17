"""Generate a mooring table: ``python -m mooring_fmu.build_table [--out FILE] [options]``.

Without options this regenerates the shipped default (the line table of the calibrated baseline
hexagon, ~1 min of MoorPy solves) into ``mooring_fmu/data/hexagon_mooring_table.h5``.
``--most FILE.mat`` also writes the WEC-Sim/MOST 6-D layout on the pose grid (``--half-range``,
``--counts``, ``--power``), sampled from the line table; ``--pose-table`` instead solves MoorPy
at every pose of that grid (minutes) and writes that 6-D table to ``--out`` (and ``--most``).
"""

from __future__ import annotations

import argparse
import math
import time

from hexsim_common.logs import setup_logging
from mooring_fmu.line_table import DEFAULT_SPACING, generate_line_table
from mooring_fmu.lines import calibrate_diameter_scale, hexagon_spec, line_data, oc4_semi_spec
from mooring_fmu.table import (
    DEFAULT_TABLE,
    GridSpec,
    export_most,
    generate_table,
    pose_table,
    save_table,
)


def main(argv: list[str] | None = None) -> int:
    d = GridSpec()
    p = argparse.ArgumentParser(prog="python -m mooring_fmu.build_table", description=__doc__)
    p.add_argument("--out", default=str(DEFAULT_TABLE), help="HDF5 file to write")
    p.add_argument("--most", default=None, help="also write a WEC-Sim/MOST .mat file")
    p.add_argument("--system", choices=["hexagon", "oc4"], default="hexagon")
    p.add_argument(
        "--target",
        type=float,
        default=line_data()["hexagon"]["mooring_target_N"],
        help="hexagon: vertical pull at rest to calibrate the diameter to [N]",
    )
    p.add_argument("--scale", type=float, default=None, help="diameter scale (skips calibration)")
    p.add_argument("--spacing", type=float, default=DEFAULT_SPACING,
                   help="line table: span and height spacing [m]")  # fmt: skip
    p.add_argument("--pose-table", action="store_true",
                   help="write a 6-D pose table solved by MoorPy at every grid pose")  # fmt: skip
    p.add_argument(
        "--half-range",
        type=float,
        nargs=6,
        default=[*d.half_range[:3], *(math.degrees(a) for a in d.half_range[3:])],
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="pose grid half-ranges [m m m deg deg deg]",
    )
    p.add_argument("--counts", type=int, nargs=6, default=list(d.counts), help="pose grid points")
    p.add_argument("--power", type=float, default=d.horizontal_power, help="surge/sway spacing")
    p.add_argument("--workers", type=int, default=None, help="processes (default min(2, cores))")
    args = p.parse_args(argv)
    setup_logging()
    hr = (*args.half_range[:3], *(math.radians(a) for a in args.half_range[3:]))
    grid = GridSpec(tuple(hr), tuple(args.counts), args.power)
    if args.system == "oc4":
        spec = oc4_semi_spec()
    else:
        base = hexagon_spec()
        s = args.scale if args.scale is not None else calibrate_diameter_scale(args.target, base)
        spec = base.with_scale(s)
        print(
            f"diameter scale s = {s:.5f} (paper: {line_data()['hexagon']['paper_diameter_scale']})"
        )
    t0 = time.perf_counter()
    if args.pose_table:
        table = most = generate_table(spec, grid, args.workers)
        print(f"{grid.size} poses in {time.perf_counter() - t0:.1f} s")
    else:
        table = generate_line_table(spec, args.spacing)
        print(f"{table.hf.size} line solves in {time.perf_counter() - t0:.1f} s")
        most = pose_table(table, grid) if args.most else None
    print(f"wrote {save_table(table, args.out)}")
    if args.most:
        print(f"wrote {export_most(most, args.most)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
