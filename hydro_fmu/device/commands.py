"""``hexsim device build|info|platform``: device FMUs from device files (docs/devices.md); ``device
run`` is the master's (:mod:`orchestrator.device_runs`)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def _build(args: argparse.Namespace) -> int:
    from hydro_fmu.device.build import build_device_fmu

    print(f"built {build_device_fmu(args.device, args.out)}")
    return 0


def _info(args: argparse.Namespace) -> int:
    import numpy as np

    from hydro_fmu.device.model import build_device_model

    m = build_device_model(args.device)
    print(f"device {m.device.name}: coordinates {', '.join(m.coordinate_names)}")
    print("natural periods [s]: " + ", ".join(f"{p:.3f}" for p in m.natural_periods()))
    print(f"{'T [s]':>6} " + " ".join(f"{c:>22}" for c in m.coordinate_names))
    for period in args.periods:
        x = m.response(2 * np.pi / period)
        cells = " ".join(f"{abs(v):10.4f} {np.degrees(np.angle(v)):+7.1f} deg" for v in x)
        print(f"{period:6.2f} {cells}")
    return 0


def _platform(args: argparse.Namespace) -> int:
    from hydro_fmu.device.platform import write_platform_device
    from hydro_fmu.io.bemio import BASELINE_FILE, read_database

    db_file = Path(args.database) if args.database else BASELINE_FILE
    out = Path(args.out)
    rel = Path(os.path.relpath(db_file.resolve(), out.resolve().parent))
    out.parent.mkdir(parents=True, exist_ok=True)
    write_platform_device(read_database(db_file), rel, out)
    print(f"wrote {out} and its hull meshes (database {db_file})")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("device", help="device FMUs from device files (RM3, OSWEC, yours)")
    dsub = p.add_subparsers(dest="device_command", metavar="ACTION", required=True)
    b = dsub.add_parser("build", help="build a device FMU")
    b.add_argument("device", help="device file, or a shipped device: rm3, oswec")
    b.add_argument("--out", default=None, help="FMU path (default fmus/<name>.fmu)")
    b.set_defaults(func=_build)
    g = dsub.add_parser("platform", help="write our platform's device file from its database")
    g.add_argument("--database", default=None, help="hexsim BEMIO h5 (default: the baseline)")
    g.add_argument("--out", default="platform.toml")
    g.set_defaults(func=_platform)
    i = dsub.add_parser("info", help="coordinates, natural periods, frequency-domain RAOs")
    i.add_argument("device")
    i.add_argument("--periods", type=float, nargs="+", default=[5, 6, 8, 10, 12, 14])
    i.set_defaults(func=_info)
