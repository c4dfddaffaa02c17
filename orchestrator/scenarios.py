"""Scenarios as TOML: what to run (system, times, algorithm), the sea and wind, PTO and controller
settings, parameter overrides by FMU variable name, what to record. Degrees at this edge only.

Example (every key optional except ``duration`` and ``step``)::

    name = "baseline-0deg"          # names results/<name>.h5: a plain file name, no folders
    system = "hexplatform"          # the built system fmus/hexplatform.ssp, or a path to an .ssp
    duration = 600.0                # s
    step = 0.02                     # communication step h [s]
    algorithm = "gauss-seidel"      # or "jacobi"
    order = ["hydro", "turbine", "mooring"]
    workers = 1                     # processes stepping FMUs at once (0/1: serial; 2+, "auto")
    seed = 1                        # default for waves.seed and wind.seed; 0 .. 2**31 - 1
    preset = "default"              # modelling choices (orchestrator.presets): or "paper"
    [substeps]                      # per-FMU step multiples (multi-rate)
    hydro = 1
    [waves]                         # -> hydro.wave_*  (none, regular, jonswap, spectrum, elevation)
    kind = "jonswap"
    height = 2.85                   # H or Hm0 [m]
    period = 10.04                  # [s]
    period_type = "Te"              # or "Tp" (default)
    heading = 0.0                   # deg, direction the waves travel to
    gamma = 3.3
    ramp = 50.0                     # s
    # file = "sea.csv"              # spectrum: f [Hz], S [m2/Hz]; elevation: t [s], eta [m]
                                    # (relative to the scenario file's folder)
    [wind]                          # -> turbine.wind_*  (kind: steady, turbulent, file)
    kind = "turbulent"
    speed = 11.35                   # mean at hub [m/s]
    turbulence_intensity = 0.174
    direction = 0.0                 # deg
    [pto]                           # -> hydro.pto_damping_1..3, hydro.pto_stiffness_1..3
    damping = [1e7, 1e7, 1e7]
    [controller]                    # -> turbine.<name>, by the turbine FMU's parameter names
    [parameters]                    # any FMU variable: "hydro.wave_height" = 2.0
    [output]
    variables = ["hydro.*", "turbine.power_elec"]   # names or glob patterns
    interval = 0.1                  # s, a multiple of step (default: every step)

Headings and directions are in degrees here and in radians in the FMUs. A JONSWAP period given
as ``period_type = "Te"`` (energy period) is converted to the peak period the hydro FMU takes.
Wave files (``kind = "spectrum"`` or ``"elevation"``) are passed to the hydro FMU as an absolute
path; ``period`` then only sets the automatic PTO damping (K_p,opt at that period).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from hexsim_common.errors import HexsimInputError, HexsimInputErrors
from hydro_fmu.timedomain.waves import te_over_tp
from orchestrator.cosim.settings import ALGORITHMS, MAX_STEPS, check_workers
from orchestrator.presets import DEFAULT_PRESET, PRESETS, preset_parameters

BUILTIN = ("still-water", "baseline-0deg", "baseline-60deg")
DEFAULT_SYSTEM = "hexplatform"
WAVE_KINDS = {"none": 0, "regular": 1, "jonswap": 2, "spectrum": 3, "elevation": 4}
FILE_WAVE_KINDS = ("spectrum", "elevation")  # read from waves.file
WIND_KINDS = {"steady": 0, "turbulent": 1, "file": 2}
TOP_KEYS = {
    "name", "description", "system", "duration", "step", "start", "algorithm", "order",
    "substeps", "seed", "waves", "wind", "pto", "controller", "parameters", "output",
    "divergence_limit", "preset", "workers",
}  # fmt: skip
WAVE_KEYS = {"kind", "height", "period", "period_type", "heading", "gamma", "seed", "ramp", "file"}
WIND_KEYS = {"kind", "speed", "turbulence_intensity", "seed", "direction", "file"}
SEED_MAX = 2**31 - 1  # the FMUs' seeds are FMI Integer (32-bit signed)


@dataclass
class Scenario:
    """A validated scenario; :meth:`start_values` gives what the master sets in each FMU."""

    name: str
    duration: float
    step: float
    text: str = ""
    description: str = ""
    system: str = DEFAULT_SYSTEM
    start: float = 0.0
    algorithm: str = "gauss-seidel"
    order: list[str] | None = None
    substeps: dict[str, int] = field(default_factory=dict)
    seed: int | None = None
    waves: dict[str, Any] | None = None
    wind: dict[str, Any] | None = None
    pto: dict[str, Any] | None = None
    controller: dict[str, Any] | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    outputs: list[str] = field(default_factory=lambda: ["*"])
    output_interval: float | None = None
    divergence_limit: float = 1e15
    workers: int | str = 1  # orchestrator.cosim.settings.worker_lanes
    base_dir: Path | None = None  # folder a relative ``system`` path is relative to
    preset: str = DEFAULT_PRESET  # orchestrator.presets: its values first, overridden below
    overrides: dict[str, Any] = field(default_factory=dict)

    @property
    def record_every(self) -> int:
        if not self.output_interval:
            return 1
        return max(1, int(round(self.output_interval / self.step)))

    def system_path(self, fmus_dir: str | Path) -> Path:
        """The system file: ``<fmus_dir>/hexplatform.ssp`` for the built system, else the path."""
        if self.system == DEFAULT_SYSTEM:
            return Path(fmus_dir) / f"{DEFAULT_SYSTEM}.ssp"
        p = Path(self.system)
        return p if p.is_absolute() or self.base_dir is None else self.base_dir / p

    def wave_file_path(self) -> Path:
        """``waves.file`` as an absolute path (a relative one is relative to the scenario's
        folder, or to the working directory for a scenario without a file)."""
        return resolve_path(self.waves["file"], self.base_dir)

    def start_values(self) -> dict[str, dict[str, Any]]:
        """{component: {variable: value}} in SI units/radians, for the master."""
        out: dict[str, dict[str, Any]] = {}

        def put(full: str, value: Any) -> None:
            comp, var = full.split(".", 1)
            out.setdefault(comp, {})[var] = value

        for full, value in preset_parameters(self.preset).items():
            put(full, value)

        if self.waves is not None:
            w = self.waves
            kind = w.get("kind", "none")
            put("hydro.wave_kind", WAVE_KINDS[kind])
            if kind != "none":
                put("hydro.wave_height", float(w.get("height", 0.0)))
                period = float(w.get("period", 10.0))
                gamma = float(w.get("gamma", 3.3))
                if kind == "jonswap" and w.get("period_type", "Tp") == "Te":
                    period /= te_over_tp(gamma)
                put("hydro.wave_period", period)
                put("hydro.wave_heading", math.radians(float(w.get("heading", 0.0))))
                put("hydro.wave_gamma", gamma)
                put("hydro.wave_seed", int(w.get("seed", self.seed or 0)))
            if kind in FILE_WAVE_KINDS:
                put("hydro.wave_file", str(self.wave_file_path()))
            if "ramp" in w:
                put("hydro.ramp_time", float(w["ramp"]))
        if self.wind is not None:
            w = self.wind
            kind = w.get("kind", "steady")
            put("turbine.wind_kind", WIND_KINDS[kind])
            put("turbine.wind_speed", float(w.get("speed", 0.0)))
            put("turbine.wind_direction", math.radians(float(w.get("direction", 0.0))))
            if kind == "turbulent":
                put("turbine.turbulence_intensity", float(w.get("turbulence_intensity", 0.0)))
                put("turbine.wind_seed", int(w.get("seed", self.seed or 0)))
            if kind == "file":
                put("turbine.wind_file", str(w["file"]))
        if self.pto is not None:
            for key, var in (("damping", "pto_damping"), ("stiffness", "pto_stiffness")):
                for i, v in enumerate(self.pto.get(key, []) or []):
                    put(f"hydro.{var}_{i + 1}", float(v))
        for key, value in (self.controller or {}).items():
            put(f"turbine.{key}", value)
        for full, value in self.parameters.items():
            put(full, value)
        return out


def resolve_path(path: str | Path, base_dir: Path | None) -> Path:
    """``path`` made absolute against ``base_dir`` (the working directory if None)."""
    p = Path(path).expanduser()
    if not p.is_absolute():
        p = (base_dir or Path.cwd()) / p
    return p.resolve()


def _num(errors, key, value, lo=None, hi=None, positive=False, integer=False):
    ok_type = int if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, ok_type) or not math.isfinite(value):
        kind = "an integer" if integer else "a finite number"
        errors.append(HexsimInputError(key, f"must be {kind}, got {value!r}"))
        return None
    if positive and value <= 0:
        errors.append(HexsimInputError(key, f"must be > 0, got {value}"))
    if lo is not None and value < lo:
        errors.append(HexsimInputError(key, f"must be >= {lo}, got {value}"))
    if hi is not None and value > hi:
        errors.append(HexsimInputError(key, f"must be <= {hi}, got {value}"))
    return value


def _table(errors, data: dict, key: str) -> dict | None:
    """``data[key]`` if it is a table (None when absent); else an error and an empty table."""
    value = data.get(key)
    if value is None or isinstance(value, dict):
        return value
    errors.append(HexsimInputError(key, f"must be a table, got {type(value).__name__} {value!r}"))
    return {}


def _choice(errors, key: str, value, choices) -> None:
    if not isinstance(value, str) or value not in choices:
        errors.append(HexsimInputError(key, f"must be one of {list(choices)}, got {value!r}"))


def _plain_name(errors, name) -> None:
    """A scenario name names the result file ``results/<name>.h5``: a plain file name only."""
    bad = (
        not isinstance(name, str)
        or name in ("", ".", "..")
        or any(c in name for c in "/\\\0")
        or name != name.strip()
    )
    if bad:
        errors.append(
            HexsimInputError(
                "name", f"must be a plain file name (no folders, '/', '\\' or '..'), got {name!r}"
            )
        )


def _step_count(errors, duration, step, key: str = "duration") -> None:
    """Refuse a duration that is no whole number of steps, or more than MAX_STEPS of them."""
    n = duration / step
    if not math.isfinite(n) or n > MAX_STEPS:
        errors.append(
            HexsimInputError(key, f"{duration} s at step {step} s is {n:.3g} steps (> {MAX_STEPS})")
        )
    elif abs(n - round(n)) > 1e-6 * max(n, 1.0):
        errors.append(
            HexsimInputError(key, f"{duration} s is not a whole number of steps {step} s")
        )


def _wave_file(errors, path, kind: str, base_dir: Path | None) -> None:
    """waves.file of a spectrum/elevation sea: a path to an existing file."""
    if not isinstance(path, str) or not path:
        errors.append(HexsimInputError("waves.file", f"is required (a CSV path) for {kind} waves"))
        return
    full = resolve_path(path, base_dir)
    if not full.is_file():
        rel = f" (relative to {base_dir})" if base_dir and not Path(path).is_absolute() else ""
        errors.append(HexsimInputError("waves.file", f"no such file: {full}{rel}"))


def _unknown(errors, table: dict, allowed: set, prefix: str) -> None:
    for k in table:
        if k not in allowed:
            errors.append(
                HexsimInputError(f"{prefix}{k}", f"unknown key (known: {sorted(allowed)})")
            )


def parse_scenario(text: str, source: str = "scenario", base_dir: Path | None = None) -> Scenario:
    """Parse and validate a scenario's TOML text; every problem is listed in one error."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise HexsimInputError(source, f"not valid TOML: {exc}") from None
    e: list[HexsimInputError] = []
    _unknown(e, data, TOP_KEYS, "")
    for key in ("duration", "step"):
        if key not in data:
            e.append(HexsimInputError(key, "is required"))
    duration = _num(e, "duration", data.get("duration", 1.0), positive=True)
    step = _num(e, "step", data.get("step", 1.0), positive=True)
    start = _num(e, "start", data.get("start", 0.0))
    if duration and step and duration > 0 and step > 0:
        _step_count(e, duration, step)
    _plain_name(e, data.get("name", Path(source).stem))
    for key in ("system", "description"):
        if key in data and not isinstance(data[key], str):
            e.append(HexsimInputError(key, f"must be a string, got {data[key]!r}"))
    algorithm = data.get("algorithm", "gauss-seidel")
    _choice(e, "algorithm", algorithm, ALGORITHMS)
    order = data.get("order")
    if order is not None and not (
        isinstance(order, list) and all(isinstance(o, str) for o in order)
    ):
        e.append(HexsimInputError("order", "must be a list of component names"))
    substeps = data.get("substeps", {})
    if not isinstance(substeps, dict):
        e.append(HexsimInputError("substeps", "must be a table {component = n}"))
        substeps = {}
    for k, v in substeps.items():
        _num(e, f"substeps.{k}", v, lo=1, integer=True)
    seed = data.get("seed")
    if seed is not None:
        _num(e, "seed", seed, lo=0, hi=SEED_MAX, integer=True)

    waves = _table(e, data, "waves")
    if waves is not None:
        _unknown(e, waves, WAVE_KEYS, "waves.")
        kind = waves.get("kind", "none")
        _choice(e, "waves.kind", kind, WAVE_KINDS)
        if kind in ("regular", "jonswap"):
            for key in ("height", "period"):
                if key not in waves:
                    e.append(HexsimInputError(f"waves.{key}", f"is required for {kind} waves"))
        _num(e, "waves.height", waves.get("height", 0.0), lo=0.0, hi=30.0)
        _num(e, "waves.period", waves.get("period", 10.0), positive=True, hi=60.0)
        _num(e, "waves.heading", waves.get("heading", 0.0), lo=-360.0, hi=360.0)
        _num(e, "waves.gamma", waves.get("gamma", 3.3), lo=1.0, hi=20.0)
        _num(e, "waves.seed", waves.get("seed", 0), lo=0, hi=SEED_MAX, integer=True)
        _num(e, "waves.ramp", waves.get("ramp", 0.0), lo=0.0)
        if kind in FILE_WAVE_KINDS:
            _wave_file(e, waves.get("file"), kind, base_dir)
        _choice(e, "waves.period_type", waves.get("period_type", "Tp"), ("Tp", "Te"))
    wind = _table(e, data, "wind")
    if wind is not None:
        _unknown(e, wind, WIND_KEYS, "wind.")
        kind = wind.get("kind", "steady")
        _choice(e, "wind.kind", kind, WIND_KINDS)
        if kind == "file" and not isinstance(wind.get("file"), str):
            e.append(HexsimInputError("wind.file", "is required (a path) for kind = 'file'"))
        _num(e, "wind.speed", wind.get("speed", 0.0), lo=0.0, hi=70.0)
        _num(e, "wind.turbulence_intensity", wind.get("turbulence_intensity", 0.0), lo=0.0, hi=1.0)
        _num(e, "wind.seed", wind.get("seed", 0), lo=0, hi=SEED_MAX, integer=True)
        _num(e, "wind.direction", wind.get("direction", 0.0), lo=-360.0, hi=360.0)
    pto = _table(e, data, "pto")
    if pto is not None:
        _unknown(e, pto, {"damping", "stiffness"}, "pto.")
        for key in ("damping", "stiffness"):
            if key in pto:
                vals = pto[key]
                if not (isinstance(vals, list) and len(vals) == 3):
                    e.append(HexsimInputError(f"pto.{key}", "must be a list of 3 values (flaps)"))
                    continue
                for i, v in enumerate(vals):
                    _num(e, f"pto.{key}[{i}]", v, lo=0.0)
    controller = data.get("controller")
    if controller is not None and not isinstance(controller, dict):
        e.append(HexsimInputError("controller", "must be a table of turbine parameters"))
    params = _table(e, data, "parameters") or {}
    for full in params:
        if "." not in full:
            e.append(HexsimInputError(f"parameters.{full}", "must be 'component.variable'"))
    output = _table(e, data, "output") or {}
    _unknown(e, output, {"variables", "interval"}, "output.")
    variables = output.get("variables", ["*"])
    if not (isinstance(variables, list) and all(isinstance(v, str) for v in variables)):
        e.append(HexsimInputError("output.variables", "must be a list of names or patterns"))
    interval = output.get("interval")
    if interval is not None and _num(e, "output.interval", interval, positive=True) and step:
        n = interval / step
        if n < 1 - 1e-9 or abs(n - round(n)) > 1e-6 * n:
            e.append(HexsimInputError("output.interval", f"must be a multiple of step {step}"))
    limit = _num(e, "divergence_limit", data.get("divergence_limit", 1e15), positive=True)
    workers = data.get("workers", 1)
    bad_workers = check_workers(workers)
    if bad_workers is not None:
        e.append(bad_workers)
    preset = data.get("preset", DEFAULT_PRESET)
    if preset not in PRESETS:
        e.append(HexsimInputError("preset", f"must be one of {list(PRESETS)}, got {preset!r}"))
    if e:
        raise HexsimInputErrors(e, context=f"scenario {source}")
    return Scenario(
        name=data.get("name", Path(source).stem),
        description=data.get("description", ""),
        text=text,
        system=data.get("system", DEFAULT_SYSTEM),
        duration=float(duration),
        step=float(step),
        start=float(start),
        algorithm=algorithm,
        order=order,
        substeps=dict(substeps),
        seed=seed,
        waves=waves,
        wind=wind,
        pto=pto,
        controller=controller,
        parameters=dict(params),
        outputs=list(variables),
        output_interval=interval,
        divergence_limit=float(limit),
        workers=workers,
        base_dir=base_dir,
        preset=preset,
    )


def builtin_text(name: str) -> str:
    """The TOML text of a built-in scenario."""
    return resources.files("orchestrator").joinpath(f"data/scenarios/{name}.toml").read_text()


def load_scenario(
    name_or_path: str | Path, duration: float | None = None, step: float | None = None
) -> Scenario:
    """A built-in scenario by name, or a TOML file; optional duration/step overrides."""
    key = str(name_or_path)
    if key in BUILTIN:
        scen = parse_scenario(builtin_text(key), source=key)
    else:
        path = Path(key)
        if not path.is_file():
            raise HexsimInputError(
                key, f"no such scenario file, and not a built-in scenario ({', '.join(BUILTIN)})"
            )
        scen = parse_scenario(path.read_text(), source=str(path), base_dir=path.parent.resolve())
    return with_overrides(scen, duration=duration, step=step)


def with_overrides(scen: Scenario, duration: float | None = None, step: float | None = None):
    """``scen`` with a new duration and/or step, re-validated (the overrides are recorded)."""
    errors = []
    if duration is not None:
        if _num(errors, "--duration", duration, positive=True) is not None and not errors:
            scen.duration = float(duration)
            scen.overrides["duration"] = float(duration)
    if step is not None:
        if _num(errors, "--dt", step, positive=True) is not None and not errors:
            scen.step = float(step)
            scen.overrides["step"] = float(step)
            if scen.output_interval and scen.output_interval < scen.step:
                scen.output_interval = scen.step
    if not errors:
        _step_count(errors, scen.duration, scen.step)
    if errors:
        raise HexsimInputErrors(errors, context=f"scenario {scen.name}")
    return scen
