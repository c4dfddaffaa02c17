"""A device file's optional ``[fmu]`` table: how its FMU publishes its variables.

By default a device FMU's variable names come from the device (``hydro_fmu.device_slave``):
``<coordinate>``, ``<body>_x``, ``<joint>_damping``, ``<point>_Fx`` ... The ``[fmu]`` table
declares another interface for the same model, key by key:

``names``        table: device variable name -> published FMU name (any output, input or
                 parameter; each published name once, but one published parameter may set
                 several device parameters of one unit, e.g. today's ``drag_flap`` the three
                 hinges' ``<coordinate>_quadratic_drag``; checked when the FMU is built)
``convolution_kernel`` the kernel of the FMU's ``radiation = 1`` (every pair convolved):
                 ``"tabulated"`` (default: K(t) = (2/pi) int B cos(wt) dw as tabulated, WEC-Sim's;
                 RM3 needs it) or ``"matched"`` (matched to the BEM data at the step:
                 today's platform FMU, ``RadiationModel.convolution``)
``database_device`` optional: the generator that makes the whole device file from a database
                 (``"platform"``: ``hydro_fmu.device.platform``); with the FMU parameter
                 ``database_file`` set, the device is generated from that database (bodies,
                 drag members, end stops, PI gains) and must have the file's variables;
                 without it the database replaces ``[database] file`` for the file's bodies
``[[fmu.load_inputs]]`` several load sources entering at one load point, summed: ``point`` (a
                 load point) and ``prefix`` (inputs ``<prefix>_Fx .. _Mz``); default one source
                 per load point, named after it
``accelerations`` load points whose acceleration ``<point>_ax .. _alphaz`` (reference-point
                 linear, angular, global) is published
``parameters``   table: start values of the FMU's parameters (device names), e.g.
                 ``internal_step = 0.02``
``jonswap_band`` ``"database"`` (default: the JONSWAP components span the database's
                 frequencies) or ``"peak"`` (0.5 .. 5 times the peak frequency, hexsim's
                 platform FMU)

Our platform's generated file (``device.platform``) declares today's hydro FMU names this way.
"""

from __future__ import annotations

from dataclasses import dataclass, field

JONSWAP_BANDS = ("database", "peak")
KEYS = {"names", "load_inputs", "accelerations", "parameters", "jonswap_band", "database_device",
        "convolution_kernel"}
KERNELS = ("tabulated", "matched")  # convolution_kernel
GENERATORS = ("platform",)  # database_device


@dataclass
class FmuInterface:
    """The parsed ``[fmu]`` table (empty: the device's own names)."""

    names: dict[str, str] = field(default_factory=dict)
    load_inputs: list[tuple[str, str]] | None = None  # (prefix, load point); None: default
    accelerations: list[str] = field(default_factory=list)
    parameters: dict[str, float | int | bool] = field(default_factory=dict)
    jonswap_band: str = "database"
    database_device: str | None = None  # the generator of the device from a database
    convolution_kernel: str = "tabulated"  # of the FMU's radiation = 1

    def name(self, device_name: str) -> str:
        """The published name of the device variable ``device_name``."""
        return self.names.get(device_name, device_name)

    def sources(self, load_points: list[str]) -> list[tuple[str, str]]:
        """(prefix, load point) of every load source."""
        return self.load_inputs if self.load_inputs is not None else [(p, p) for p in load_points]


def parse_interface(c, table, load_points: set[str]) -> FmuInterface:
    """The ``[fmu]`` table checked (problems added to the file's collector ``c``)."""
    out = FmuInterface()
    if table is None:
        return out
    if not isinstance(table, dict):
        c.add("fmu", "must be a table")
        return out
    for k in table:
        if k not in KEYS:
            c.add(f"fmu.{k}", f"unknown key (known: {', '.join(sorted(KEYS))})")
    names = table.get("names", {})
    if not isinstance(names, dict):
        c.add("fmu.names", "must be a table of device name = FMU name")
        names = {}
    for k, v in names.items():
        if c.name(f"fmu.names.{k}", v):
            out.names[k] = v
    if "load_inputs" in table:
        raw = table["load_inputs"]
        out.load_inputs = []
        if not isinstance(raw, list):
            c.add("fmu.load_inputs", "must be a list of tables (point, prefix)")
            raw = []
        for i, t in enumerate(raw):
            w = f"fmu.load_inputs[{i}]"
            if not isinstance(t, dict) or set(t) != {"point", "prefix"}:
                c.add(w, f"must be a table of point and prefix, got {t!r}")
                continue
            if t["point"] not in load_points:
                c.add(f"{w}.point", f"{t['point']!r} is not a load point")
            elif c.name(f"{w}.prefix", t["prefix"]):
                out.load_inputs.append((t["prefix"], t["point"]))
        prefixes = [p for p, _ in out.load_inputs]
        for p in sorted({p for p in prefixes if prefixes.count(p) > 1}):
            c.add("fmu.load_inputs", f"prefix {p!r} used twice")
    acc = table.get("accelerations", [])
    if not isinstance(acc, list) or any(a not in load_points for a in acc):
        c.add("fmu.accelerations", f"must be a list of load points, got {acc!r}")
    else:
        out.accelerations = list(acc)
    params = table.get("parameters", {})
    if not isinstance(params, dict) or not all(
        isinstance(v, int | float | bool) for v in params.values()
    ):
        c.add("fmu.parameters", f"must be a table of numbers or booleans, got {params!r}")
    else:
        out.parameters = dict(params)
    band = table.get("jonswap_band", "database")
    if band not in JONSWAP_BANDS:
        c.add("fmu.jonswap_band", f"must be one of {JONSWAP_BANDS}, got {band!r}")
    else:
        out.jonswap_band = band
    kernel = table.get("convolution_kernel", "tabulated")
    if kernel not in KERNELS:
        c.add("fmu.convolution_kernel", f"must be one of {KERNELS}, got {kernel!r}")
    else:
        out.convolution_kernel = kernel
    gen = table.get("database_device")
    if gen is not None and gen not in GENERATORS:
        c.add("fmu.database_device", f"must be one of {GENERATORS}, got {gen!r}")
    else:
        out.database_device = gen
    return out
