"""The one door from the studies to the coupled system: :func:`run_case`.

A coupled case is plain data::

    {"scenario": {...},             # a scenario as TOML data (orchestrator.scenarios format)
     "design": {...} | None,        # a design as TOML data (hydro_fmu.design.platform);
                                    # None = baseline
     "resolution": "default",       # BEM mesh resolution for a non-baseline design's database
     "mooring": {...} | None,       # the design's mooring (design_coupling.mooring_setting):
                                    #   its table is made (cached) and set as mooring.table_file
     "window": [t0, t1] | None,     # time window of the statistics below [s]
     "means": ["hydro.pitch", ...], # recorded variables averaged over the window
     "maxima": [...]}               # recorded variables whose max |value| over the window is kept

and :func:`run_case` returns a flat dict of summary figures: the master's summary keys
(``flap_power_W``, ``wec_power_W``, ``turbine_power_W``, ``pitch_max_deg``, ...), plus
``mean:<var>`` and ``absmax:<var>`` for the requested variables. It runs the scenario through the
master's Python API (``orchestrator.api``, the same engine as ``hexsim run``).
"""

from __future__ import annotations

import copy
import importlib
import math
import tempfile
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from hexsim_common.errors import HexsimInputError

HYDRO_FMU_ENV = "HEXSIM_HYDRO_FMU"  # another FMU in the hydro FMU's place (e.g. the device FMU)
RECORD_INTERVAL = 0.1  # s: the studies record every 5th step of 0.02 s (statistics only)
DATABASE_PARAMETER = "hydro.database_file"  # hydro FMU parameter: BEMIO HDF5 of the design


class CoupledSystemUnavailable(RuntimeError):
    """A piece of the coupled system (master API, built FMUs, design tools) is not there yet."""


def _module(name: str, what: str):
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        raise CoupledSystemUnavailable(f"{what} ({name}) is not available: {exc}") from exc


def builtin_scenario(name: str) -> dict[str, Any]:
    """A built-in scenario of the master as TOML data, to derive study cases from."""
    scen = _module("orchestrator.scenarios", "the master's scenarios")
    return tomllib.loads(scen.builtin_text(name))


def with_changes(base: dict[str, Any], changes: dict[str, Any]) -> dict[str, Any]:
    """Deep copy of a scenario dict with ``{"waves.heading": 30.0, ...}`` applied
    (``"parameters.hydro.pto_mode"`` sets the FMU variable ``hydro.pto_mode``)."""
    out = copy.deepcopy(base)
    for dotted, value in changes.items():
        node = out
        if dotted.startswith("parameters."):  # FMU variable names keep their dots
            out.setdefault("parameters", {})[dotted[len("parameters.") :]] = value
            continue
        *parents, last = dotted.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[last] = value
    return out


def steady_wind_scenario(
    duration: float,
    speed: float,
    base: dict[str, Any] | None = None,
    changes: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A no-wave run in steady wind along +x: ``base`` (default the master's ``still-water``)
    with ``duration``, ``speed``, the studies' recording interval and further ``changes``."""
    return with_changes(
        base if base is not None else builtin_scenario("still-water"),
        {
            "duration": float(duration),
            "waves.kind": "none",
            "wind.kind": "steady",
            "wind.speed": float(speed),
            "wind.direction": 0.0,
            "output.interval": RECORD_INTERVAL,
            **(changes or {}),
        },
    )  # fmt: skip


def _window_stats(frame, window, means, maxima) -> dict[str, float]:
    """Means and max |x| of recorded variables over [t0, t1] (frame indexed by time)."""
    t = np.asarray(frame["time"] if "time" in frame else frame.index, dtype=float)
    lo, hi = window if window else (t[0], t[-1])
    sel = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    if not sel.any():
        raise HexsimInputError("window", f"no recorded samples in [{lo}, {hi}] s")
    res = {}
    for var in means:
        if var not in frame:
            raise HexsimInputError("means", f"variable {var!r} was not recorded")
        res[f"mean:{var}"] = float(np.mean(np.asarray(frame[var], dtype=float)[sel]))
    for var in maxima:
        if var not in frame:
            raise HexsimInputError("maxima", f"variable {var!r} was not recorded")
        res[f"absmax:{var}"] = float(np.max(np.abs(np.asarray(frame[var], dtype=float)[sel])))
    res["window_samples"] = int(sel.sum())
    return res


def prepare_system() -> tuple[str, str]:
    """Build the FMUs and the SSP system if stale (once, before the cases); (path, id).

    The id (SHA-256 of the .ssp, which holds the three FMUs) goes into every coupled case's
    inputs, so results of other FMU builds are never mixed into a study. With the environment
    variable ``HEXSIM_HYDRO_FMU`` = an FMU file (e.g. our platform's device FMU from
    ``hexsim device platform`` + ``hexsim device build``), that FMU takes the hydro FMU's place
    (``System.swap``; the system saved beside that file as ``<stem>_system.ssp``).
    """
    import hashlib
    import os

    hx = _module("orchestrator.hexplatform", "the master's system builder")
    path = Path(hx.ensure_built(hx.default_fmus_dir()))
    other = os.environ.get(HYDRO_FMU_ENV)
    if other:
        api = _module("orchestrator.api", "the master's Python API")
        system = api.load_system(path)
        system.swap("hydro", other)
        path = system.save(Path(other).with_name(Path(other).stem + "_system.ssp"))
        system.close()
    return str(path), hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def run_case(case: dict[str, Any], system: str | None = None) -> dict[str, Any]:
    """Run one coupled case through the master's Python API; its summary figures.

    ``system`` is the .ssp to run (from :func:`prepare_system`); None lets the master resolve
    (and if needed build) the scenario's own system.
    """
    api = _module("orchestrator.api", "the master's Python API")
    if "scenario" not in case:
        raise HexsimInputError("case", "needs a 'scenario'")
    scenario = api.parse_scenario(_toml_text(case["scenario"]), source="study case")
    with tempfile.TemporaryDirectory(prefix="hexsim-case-") as tmp:
        if case.get("design"):
            db = design_database(case["design"], case.get("resolution", "default"), Path(tmp))
            scenario.parameters[DATABASE_PARAMETER] = str(db)
        if case.get("mooring"):  # the design's mooring table (design_coupling.mooring_setting)
            from orchestrator.studies.design_coupling import (
                MOORING_TABLE_PARAMETER,
                mooring_table_file,
            )

            scenario.parameters[MOORING_TABLE_PARAMETER] = str(mooring_table_file(case["mooring"]))
        result = api.run(system, scenario, out=Path(tmp) / "run.h5")
        if result.outcome is not None and result.outcome.error:
            raise RuntimeError(f"coupled run stopped early: {result.outcome.error}")
        summary = dict(result.summary())
        if case.get("means") or case.get("maxima"):
            summary.update(
                _window_stats(
                    result.df, case.get("window"), case.get("means", []), case.get("maxima", [])
                )
            )
    return {  # None: the variable was not recorded (summary convention); dropped
        k: ([math.nan if x is None else x for x in v] if isinstance(v, list) else v)
        for k, v in summary.items()
        if isinstance(v, (int, float, str, list, bool))
    }


def design_database(design: dict[str, Any], resolution: str, folder: Path) -> Path:
    """Hydro database of a design as BEMIO HDF5 in ``folder`` (the BEM issue's cached solve:
    an unchanged design/resolution is read from the cache; the stability gate refuses unstable
    designs before solving)."""
    bem = _module("hydro_fmu.bem.solve", "the BEM solver")
    bemio = _module("hydro_fmu.io.bemio", "the BEMIO writer")
    from orchestrator.studies.statics import make_design

    db = bem.build_hydro_database(
        make_design(design), resolution, bem.default_settings(resolution), use_cache=True
    )
    return Path(bemio.write_bemio_h5(db, Path(folder) / "hydro_db.h5"))


def _toml_text(data: dict[str, Any]) -> str:
    """Minimal TOML writer for scenario data (tables, arrays, numbers, strings, booleans)."""
    lines: list[str] = []

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v)
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        raise HexsimInputError("scenario", f"cannot write {type(v).__name__} as TOML")

    def table(prefix: str, d: dict[str, Any]) -> None:
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict)}
        subs = {k: v for k, v in d.items() if isinstance(v, dict)}
        if prefix and (scalars or not subs):
            lines.append(f"[{prefix}]")
        for k, v in scalars.items():
            lines.append(f'"{k}" = {value(v)}' if "." in k else f"{k} = {value(v)}")
        for k, v in subs.items():
            table(f"{prefix}.{k}" if prefix else k, v)

    table("", data)
    return "\n".join(lines) + "\n"
