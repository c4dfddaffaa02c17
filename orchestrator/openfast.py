"""OpenFAST-style channel tables: a result as .out/.outb, and OpenFAST output read as a run.

A channel with an OpenFAST equivalent takes OpenFAST's name and unit (:data:`CHANNELS`); the others
keep hexsim's name and SI unit. ``.outb`` is written by ``weio`` (the reader/writer library of
pyDatView, ``weio.fast_output_file.writeBinary``: OpenFAST's FileFmtID 4, int16 with a scale and
offset per channel, so a value is kept to 1/65535 of its channel's range); ``.out`` is OpenFAST's
tab-separated text with 7 significant digits. :func:`read_openfast` reads either (through ``weio``)
into the DataFrame form of :func:`orchestrator.results.load_results`: index ``time`` [s],
``df.attrs["units"]`` and ``df.attrs["meta"]``; channels with a hexsim equivalent come back under
hexsim's name in SI, so an OpenFAST run and a hexsim run can be compared channel by channel.

Not mapped, because OpenFAST has no channel of the same meaning: ``turbine.tower_base_moment`` is
the resultant bending moment (OpenFAST's TwrBsMxt/TwrBsMyt are its signed components), and
``turbine.thrust`` is aerodynamic only (OpenFAST's RotThrust includes the rotor weight along the
tilted shaft), so it goes out as AeroDyn's RtAeroFxh.
"""

from __future__ import annotations

import math
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from hexsim_common.errors import HexsimInputError

DEG = 180.0 / math.pi
RPM = 30.0 / math.pi
# hexsim name -> (OpenFAST name, OpenFAST unit, factor from hexsim's SI value)
CHANNELS: dict[str, tuple[str, str, float]] = {
    "hydro.x": ("PtfmSurge", "m", 1.0),
    "hydro.y": ("PtfmSway", "m", 1.0),
    "hydro.z": ("PtfmHeave", "m", 1.0),
    "hydro.roll": ("PtfmRoll", "deg", DEG),
    "hydro.pitch": ("PtfmPitch", "deg", DEG),
    "hydro.yaw": ("PtfmYaw", "deg", DEG),
    "hydro.vx": ("PtfmTVxi", "m/s", 1.0),
    "hydro.vy": ("PtfmTVyi", "m/s", 1.0),
    "hydro.vz": ("PtfmTVzi", "m/s", 1.0),
    "hydro.wx": ("PtfmRVxi", "deg/s", DEG),
    "hydro.wy": ("PtfmRVyi", "deg/s", DEG),
    "hydro.wz": ("PtfmRVzi", "deg/s", DEG),
    "hydro.ax": ("PtfmTAxi", "m/s^2", 1.0),
    "hydro.ay": ("PtfmTAyi", "m/s^2", 1.0),
    "hydro.az": ("PtfmTAzi", "m/s^2", 1.0),
    "hydro.alphax": ("PtfmRAxi", "deg/s^2", DEG),
    "hydro.alphay": ("PtfmRAyi", "deg/s^2", DEG),
    "hydro.alphaz": ("PtfmRAzi", "deg/s^2", DEG),
    "hydro.wave_elevation": ("Wave1Elev", "m", 1.0),
    "turbine.power_elec": ("GenPwr", "kW", 1e-3),
    "turbine.rotor_speed": ("RotSpeed", "rpm", RPM),
    "turbine.blade_pitch": ("BldPitch1", "deg", DEG),
    "turbine.gen_torque": ("GenTq", "kN-m", 1e-3),
    "turbine.thrust": ("RtAeroFxh", "N", 1.0),
    "turbine.wind_hub": ("Wind1VelX", "m/s", 1.0),
    "turbine.wind_rotor_effective": ("RtVAvgxh", "m/s", 1.0),
    "mooring.tension1": ("FAIRTEN1", "N", 1.0),
    "mooring.tension2": ("FAIRTEN2", "N", 1.0),
    "mooring.tension3": ("FAIRTEN3", "N", 1.0),
}
FROM_OPENFAST = {of: (ours, f) for ours, (of, _, f) in CHANNELS.items()}
TEXT_EXTENSIONS = (".out",)
BINARY_EXTENSIONS = (".outb",)


def openfast_table(df) -> tuple[list[str], list[str], np.ndarray]:
    """Channel names, units and data (time first) of a hexsim DataFrame in OpenFAST's terms."""
    units = df.attrs.get("units", {})
    names, out_units, cols = ["Time"], ["s"], [df.index.to_numpy(dtype=float)]
    for c in df.columns:
        if c in CHANNELS:
            name, unit, f = CHANNELS[c]
        else:
            name, unit, f = c, units.get(c, "") or "-", 1.0
        names.append(name)
        out_units.append(unit)
        cols.append(df[c].to_numpy(dtype=float) * f)
    return names, out_units, np.column_stack(cols)


def _description(df) -> str:
    meta = df.attrs.get("meta", {})
    how = ", ".join(
        x
        for x in (meta.get("algorithm", ""), f"h = {meta['step']} s" if meta.get("step") else "")
        if x
    )
    what = " ".join(x for x in (meta.get("scenario_name", ""), f"({how})" if how else "") if x)
    return f"hexsim result {what}, exported {datetime.now(UTC):%Y-%m-%d %H:%M} UTC"


def write_openfast(df, path: str | Path) -> Path:
    """Write a hexsim DataFrame as OpenFAST ``.outb`` (binary, via weio) or ``.out`` (text)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if len(df.index) < 2:
        raise HexsimInputError(str(path), "a result needs at least two time steps to export")
    names, units, data = openfast_table(df)
    if not np.all(np.isfinite(data)):
        bad = [n for n, col in zip(names, data.T, strict=True) if not np.all(np.isfinite(col))]
        raise HexsimInputError(str(path), f"non-finite values in {', '.join(bad)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix in BINARY_EXTENSIONS:
        from weio.fast_output_file import writeBinary

        dt = np.diff(data[:, 0])
        if not np.allclose(dt, dt[0], rtol=1e-6, atol=1e-9):
            raise HexsimInputError(str(path), ".outb (FileFmtID 4) needs a constant time step")
        writeBinary(str(path), data, names, units, fileID=4, descStr=_description(df))
    elif suffix in TEXT_EXTENSIONS:
        with open(path, "w", encoding="ascii", errors="replace") as f:
            # OpenFAST's 8 header lines: names on the 7th, units on the 8th
            f.write(f"\nPredictions were generated on {datetime.now(UTC):%d-%b-%Y at %H:%M:%S}"
                    " UTC using hexsim\n linked with fmpy and pythonfmu\n\n"
                    f"Description: {_description(df)}\n\n")  # fmt: skip
            f.write("\t".join(names) + "\n")
            f.write("\t".join(f"({u})" for u in units) + "\n")
            np.savetxt(f, data, fmt="%.6E", delimiter="\t")
    else:
        raise HexsimInputError(str(path), "an OpenFAST table ends in .out or .outb")
    return path


def read_openfast(path: str | Path, hexsim_names: bool = True):
    """An OpenFAST ``.out``/``.outb`` as a DataFrame indexed by ``time`` [s], like load_results.

    With ``hexsim_names``, channels of :data:`CHANNELS` get hexsim's name and SI values.
    ``df.attrs["meta"]`` has ``source`` (the file), ``format`` and ``description``.
    """
    import pandas as pd
    from weio.fast_output_file import FASTOutputFile

    path = Path(path)
    if not path.is_file():
        raise HexsimInputError(str(path), "no such OpenFAST output file")
    try:
        # weio's unbuffered binary read fails on FileFmtID 1 (time stored) files; buffered works
        raw = FASTOutputFile(str(path), use_buffer=True)
    except Exception as exc:  # noqa: BLE001 - weio raises many kinds on a malformed file
        raise HexsimInputError(str(path), f"cannot read as an OpenFAST output: {exc}") from exc
    table = raw.toDataFrame()
    names, units = raw.channels, raw.units
    if not names or names[0].lower() != "time":
        raise HexsimInputError(str(path), "first channel is not Time")
    cols: dict[str, np.ndarray] = {}
    out_units: dict[str, str] = {"time": "s"}
    for i, (name, unit) in enumerate(zip(names[1:], units[1:], strict=True), start=1):
        values = table.iloc[:, i].to_numpy(dtype=float)
        if hexsim_names and name in FROM_OPENFAST:
            ours, f = FROM_OPENFAST[name]
            values = values / f
            unit = _si_unit(unit)
            name = ours
        cols[name] = values
        out_units[name] = "" if unit == "-" else unit
    df = pd.DataFrame(cols, index=pd.Index(table.iloc[:, 0].to_numpy(float), name="time"))
    desc = raw.description if isinstance(raw.description, str) else " ".join(raw.description)
    df.attrs["units"] = out_units
    df.attrs["meta"] = {
        "source": str(path),
        "format": "OpenFAST " + ("binary" if path.suffix.lower() == ".outb" else "text"),
        "description": desc.strip(),
        "scenario_name": path.stem,
    }
    return df


def _si_unit(of_unit: str) -> str:
    """hexsim's SI unit of a mapped channel (from the OpenFAST unit it was exported in)."""
    return {
        "deg": "rad",
        "deg/s": "rad/s",
        "deg/s^2": "rad/s2",
        "rpm": "rad/s",
        "kW": "W",
        "kN-m": "N.m",
        "m/s^2": "m/s2",
    }.get(of_unit, of_unit)


def load_run(path: str | Path):
    """A run as a DataFrame: a hexsim result (.h5) or an OpenFAST output (.out/.outb)."""
    from orchestrator.results import load_results

    path = Path(path)
    if not path.is_file():
        raise HexsimInputError(str(path), "no such result file")
    if path.suffix.lower() in TEXT_EXTENSIONS + BINARY_EXTENSIONS:
        return read_openfast(path)
    try:
        return load_results(path)
    except (OSError, KeyError) as exc:
        raise HexsimInputError(str(path), f"not a hexsim result file ({exc})") from exc
