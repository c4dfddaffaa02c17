"""Build a device FMU (``hexsim device build``) and run a device scenario (``hexsim device run``).

The FMU's resources: ``device.toml`` (the device file, its ``[database]`` pointing at
``database.h5``: the device's database, whatever its format, written as our BEMIO h5 so the FMU
needs only h5py), any hull meshes it names, and ``device_radiation.npz`` (the radiation fit, keyed
by the device and database bytes, so the FMU initialises without refitting). A device scenario
(``data/devices/scenarios.toml`` or a TOML file of the same keys) is simulated with FMPy alone,
its result written as a hexsim HDF5 result file (``orchestrator.results``).
"""

from __future__ import annotations

import hashlib
import re
import tempfile
import tomllib
from pathlib import Path

from hexsim_common.errors import HexsimInputError, HexsimInputErrors, check_positive
from hydro_fmu.device.file import DEVICES_DIR, WAVE_PERIOD, load_device

REQUIREMENTS = ["numpy>=2", "scipy>=1.11", "h5py>=3.10"]
DATABASE_FILE = "database.h5"  # the device's database in the FMU, as our BEMIO h5
SCENARIOS_FILE = DEVICES_DIR / "scenarios.toml"
SCENARIO_KEYS = {
    "device",
    "description",
    "wave_height",
    "wave_period",
    "wave_heading",
    "ramp",
    "duration",
    "step",
}


DEVICE_BUNDLE = "device_fmu"  # bundled as _hexsim_device_fmu


def radiation_key(database: Path) -> str:
    """Key of a device's shipped radiation fit: the database file's SHA-1."""
    return hashlib.sha1(Path(database).read_bytes()).hexdigest()


def _local_device_text(path: Path, db_name: str) -> str:
    """The device file with its ``[database]`` table replaced by ``db_name`` (our BEMIO h5)."""
    text = path.read_text()
    pattern = r"^\[database\][ \t]*(#.*)?$.*?(?=^\s*\[)"
    table = f'[database]\nfile = "{db_name}"\nformat = "bemio"\n\n'
    new, n = re.subn(pattern, lambda m: table, text, count=1, flags=re.S | re.M)
    if n != 1:
        raise HexsimInputError(f"device file {path}", "no [database] table followed by others")
    return new


def build_device_fmu(device: str | Path, dest: str | Path | None = None) -> Path:
    """Build the FMU of ``device`` (a device file or a shipped name) at ``dest``
    (default ``fmus/<name>.fmu``): the general device FMU (``device_slave``), with the file's
    ``[fmu]`` interface (our platform's file from ``hexsim device platform``: today's hydro FMU
    names and results)."""
    from fmu_packaging.builder import build_fmu
    from hydro_fmu.device.dynamics import DeviceDynamics
    from hydro_fmu.device.model import build_device_model, load_database
    from hydro_fmu.device_slave import DEVICE_FILE, RADIATION_FILE
    from hydro_fmu.io.bemio import write_bemio_h5

    dev = load_device(device)
    dest = Path(dest) if dest is not None else Path("fmus") / f"{dev.name}.fmu"
    src = Path(dev.source)
    with tempfile.TemporaryDirectory(prefix="hexsim_device_") as tmp:
        tmp = Path(tmp)
        db_file = write_bemio_h5(load_database(dev), tmp / DATABASE_FILE)
        text = _local_device_text(src, DATABASE_FILE)
        for b in dev.bodies:  # hull meshes: local names too
            if b.hydrostatics_mesh is not None:
                text = text.replace(
                    str(b.hydrostatics_mesh.relative_to(src.parent)), b.hydrostatics_mesh.name
                )
        (tmp / DEVICE_FILE).write_text(text)
        resources = {DEVICE_FILE: tmp / DEVICE_FILE, DATABASE_FILE: db_file}
        for b in dev.bodies:
            if b.hydrostatics_mesh is not None:
                resources[b.hydrostatics_mesh.name] = b.hydrostatics_mesh
        model = build_device_model(_fixed_period(dev))
        rad = DeviceDynamics(model).rad
        rad.save(tmp / RADIATION_FILE, key=radiation_key(db_file))
        resources[RADIATION_FILE] = tmp / RADIATION_FILE
        return build_fmu(
            "hydro_fmu",
            "device_slave",
            dest,
            requirements=REQUIREMENTS,
            resources=resources,
            exclude=("data",),  # the device's own files are resources
            bundle_as=DEVICE_BUNDLE,  # not hydro.fmu's name: both may run in one process
        )


def _fixed_period(dev):
    """``dev`` with the optimal damping at the FMU's wave period resolved to 10 s (the radiation
    fit does not depend on the PTO)."""
    import copy

    dev = copy.deepcopy(dev)
    for j in dev.joints:
        if j.pto is not None and j.pto.optimal_period == WAVE_PERIOD:
            j.pto.optimal_period = 10.0
    return dev


def is_device_scenario(name_or_path: str) -> bool:
    """A built-in device scenario name, or a TOML file with a top-level ``device`` key."""
    p = Path(name_or_path)
    if p.suffix == ".toml" and p.exists():
        try:
            return "device" in tomllib.loads(p.read_text())
        except tomllib.TOMLDecodeError:
            return False
    return name_or_path in tomllib.loads(SCENARIOS_FILE.read_text())


def load_device_scenario(name_or_path: str) -> dict:
    """A device scenario: a built-in name (``rm3-regular``) or a TOML file; checked."""
    p = Path(name_or_path)
    if p.suffix == ".toml" and p.exists():
        data, source = tomllib.loads(p.read_text()), str(p)
    else:
        builtin = tomllib.loads(SCENARIOS_FILE.read_text())
        if name_or_path not in builtin:
            raise HexsimInputError(
                "device scenario", f"{name_or_path!r}: not a file, nor one of {sorted(builtin)}"
            )
        data, source = builtin[name_or_path], f"built-in {name_or_path}"
    errors = [
        HexsimInputError(f"{source}.{k}", "unknown key") for k in data if k not in SCENARIO_KEYS
    ]
    for k in ("device", "wave_height", "wave_period", "duration", "step"):
        if k not in data:
            errors.append(HexsimInputError(f"{source}.{k}", "missing"))
    for k in ("wave_period", "duration", "step"):
        if k in data:
            try:
                check_positive(f"{source}.{k}", data[k])
            except HexsimInputError as e:
                errors.append(e)
    if errors:
        raise HexsimInputErrors(errors, context=f"device scenario {source}")
    return dict(data, name=p.stem if source == str(p) else name_or_path)


def scenario_toml(scenario: dict) -> str:
    """The scenario's keys as TOML text (what a result file records as ``scenario_toml``)."""
    lines = []
    for k in sorted(SCENARIO_KEYS | {"name"}):
        if k in scenario:
            v = scenario[k]
            lines.append(f"{k} = " + (f'"{v}"' if isinstance(v, str) else repr(float(v))))
    return "\n".join(lines) + "\n"


def device_start_values(scenario: dict) -> dict:
    """The device FMU's start values of a device scenario (regular waves from its keys)."""
    import math

    return {
        "wave_kind": 1,
        "wave_height": float(scenario["wave_height"]),
        "wave_period": float(scenario["wave_period"]),
        "wave_heading": math.radians(float(scenario.get("wave_heading", 0.0))),
        "ramp_time": float(scenario.get("ramp", 0.0)),
        "internal_step": float(scenario["step"]),
    }


def run_device_scenario(scenario: dict, fmu: str | Path):
    """Simulate ``fmu`` (the scenario's device) with FMPy: the result (numpy structured array;
    ``orchestrator.device_runs`` writes it as a hexsim result file)."""
    from fmpy import simulate_fmu

    return simulate_fmu(
        str(fmu),
        stop_time=float(scenario["duration"]),
        output_interval=float(scenario["step"]),
        start_values=device_start_values(scenario),
    )
