"""Make the turbine and the mooring FMUs follow a design: FMU parameter overrides per design.

The hydro FMU follows a design through its database (``hydro.database_file``: the design's BEM
solve with its mass allocation, tower and RNA included). The other two FMUs have their own
description of the system, for the baseline; :func:`design_coupling` gives what makes them
consistent with a design (``hydro_fmu.design.platform`` + ``hydro_fmu.design.mass``), by FMU
variable name.

Turbine (``turbine.fmu`` parameters of ``turbine_fmu/turbine_slave.py``):

- ``tower_base_height`` = z_fr, ``tower_top_height`` = z_fr + l_t (the hub follows the tower
  top inside the FMU: hub = tower top + twr2shft + overhang sin tilt);
- ``tower_base_diameter`` / ``tower_top_diameter`` = d_b / d_t, ``tower_base_thickness`` /
  ``tower_top_thickness`` = b_b / b_t (the walls: the paper's table labels these columns
  d_b^t, d_t^t, its text calls them thicknesses);
- ``rna_cog`` = the RNA's height of ``hydro_fmu.design.mass`` (tower top + ``mass.rna_offset_z``),
  ``rna_mass`` = the design's RNA mass;
- ``tower_mass`` and ``tower_cog``: relative to the FMU's defaults, which are the tapered tube of
  ``hexsim_common.tower`` (the OC4 tower, 249.6 t at 43.35 m), the same tube
  ``hydro_fmu.design.mass``
  integrates for the design: ``tower_mass`` = default × m(design) / m(baseline), ``tower_cog`` =
  z_fr + (cog − z_base)(default) × (z_G − z_fr)(design) / (z_G − z_fr)(baseline), which is the
  design's own tube. For the baseline design every override equals the FMU default.

Heights and sections are absolute: for the baseline they equal the FMU defaults (checked by
:func:`check_baseline_defaults`, and by the tests against the built FMU's model description).

Wind: the turbine FMU defines the wind speed at its own hub height (``wind_speed``, ``wind_shear``
about the hub). With ``turbine.wind_shear`` = α > 0 in the scenario, the site's wind is kept by
``wind_speed`` = U (z_hub / z_hub,baseline)^α; with the baseline scenario's α = 0 the hub wind
is the scenario's whatever the tower (the paper's turbine-power trend with l_t comes from shear).

Mooring (``mooring.fmu``): a precomputed 6-D MoorPy table, the shipped one for the baseline hexagon
(calibrated to 1.05e6 N). Its only design-dependent input is ``mooring.table_file``. A design
changes the mooring through

- its pretension target (``hydro_fmu.design.mass``: F_moor = F_b / F_b,OC4 × 1.839e6 N, which the
hydro
  database's static force at rest balances): variables that change the submerged volume (z_dr,
  l_s, w_xy, w_z, d_c, l_f; not h_f, which grows the flap above the water, nor z_fr, l_t, b_b,
  b_t, m_p^f);
- its fairleads (side midpoint, outer pontoon face, mid-height: ``mooring_fmu.lines``): z_dr,
  l_s, w_xy, w_z.

When only the target changes, the table is the shipped one with loads and tensions scaled by
k = F_moor(design) / F_moor(baseline): the chain diameter calibration scales weight, buoyancy and
EA by s², which leaves the catenary shapes unchanged and scales every load by s² exactly
(``mooring_fmu.lines``), so this is the table MoorPy would give, not an approximation. When the
fairleads move, a new table is solved with MoorPy on the shipped grid for the design's fairleads,
calibrated to 1.05e6 N × k (289,835 poses at ~0.9 ms: about 260 s of one core; cached under
``$HEXSIM_CACHE_DIR`` or ``~/.cache/hexsim``, sub-folder ``mooring``). The target is relative to
the baseline design's (1.0532e6 N) because the shipped table is calibrated to the rounded
1.05e6 N: the baseline keeps the shipped table, and each design differs from it as the mass
allocation says. Line lengths, anchors and azimuths stay the OC4 ones, as in the paper.
"""

from __future__ import annotations

import hashlib
import json
import math
from functools import lru_cache
from pathlib import Path
from typing import Any

from hexsim_common import tower
from hexsim_common.cache import cache_dir, verify, write_sealed

TURBINE = "turbine"
MOORING_TABLE_PARAMETER = "mooring.table_file"
# the turbine FMU's defaults of the parameters set here (turbine_fmu.parameters TOWER):
# the tower of hexsim_common.tower, the paper's RNA
TURBINE_DEFAULTS = {
    "tower_base_diameter": tower.BASE_DIAMETER,
    "tower_base_thickness": tower.BASE_THICKNESS,
    "tower_top_diameter": tower.TOP_DIAMETER,
    "tower_top_thickness": tower.TOP_THICKNESS,
    "tower_base_height": tower.BASE_HEIGHT,
    "tower_top_height": tower.TOP_HEIGHT,
    "tower_mass": tower.MASS,
    "tower_cog": tower.COG,
    "rna_mass": 350e3,
    "rna_cog": 87.6,
}
# rotor apex above the tower top (turbine_fmu.spec: twr2shft + overhang sin(tilt))
_HUB_ABOVE_TOWER_TOP = 1.96256 + 5.0191 * math.sin(math.radians(5.0))


def _design(design: dict[str, Any] | None):
    from orchestrator.studies.statics import make_design

    return make_design(design)


@lru_cache(maxsize=64)
def _mass(design_json: str):
    from hydro_fmu.design.mass import allocate

    return allocate(_design(json.loads(design_json)))


def mass_properties(design: dict[str, Any] | None):
    """``hydro_fmu.design.mass.allocate`` of a design given as sectioned data (cached)."""
    return _mass(json.dumps(design or {}, sort_keys=True))


def turbine_overrides(
    design: dict[str, Any] | None, wind_speed: float | None = None, wind_shear: float = 0.0
) -> dict[str, float]:
    """``{"turbine.<parameter>": value}`` making the turbine FMU's tower and RNA the design's.

    ``wind_speed`` (the scenario's mean at the baseline hub) and ``wind_shear`` (α): with α != 0
    also ``turbine.wind_speed`` at the design's hub, keeping the site's wind profile.
    """
    d = _design(design)
    mp = mass_properties(design)
    mb = mass_properties(None)
    b = _design(None)
    D = TURBINE_DEFAULTS
    cog_ratio = (mp.tower_cog_z - d.z_fr) / (mb.tower_cog_z - b.z_fr)
    values = {
        "tower_base_diameter": d.d_b,
        "tower_base_thickness": d.b_b,
        "tower_top_diameter": d.d_t,
        "tower_top_thickness": d.b_t,
        "tower_base_height": d.z_fr,
        "tower_top_height": d.tower_top_z,
        "tower_mass": D["tower_mass"] * mp.tower_mass / mb.tower_mass,
        "tower_cog": d.z_fr + (D["tower_cog"] - D["tower_base_height"]) * cog_ratio,
        "rna_mass": mp.rna_mass,
        "rna_cog": mp.rna_cog_z,
    }
    out = {f"{TURBINE}.{k}": float(v) for k, v in values.items()}
    if wind_shear and wind_speed is not None:
        hub_d = d.tower_top_z + _HUB_ABOVE_TOWER_TOP
        hub_b = b.tower_top_z + _HUB_ABOVE_TOWER_TOP
        out[f"{TURBINE}.wind_speed"] = float(wind_speed) * (hub_d / hub_b) ** float(wind_shear)
    return out


def check_baseline_defaults(tol: float = 1e-9) -> None:
    """Raise if the baseline design's overrides are not the turbine FMU's defaults."""
    for k, v in turbine_overrides(None).items():
        ref = TURBINE_DEFAULTS[k.split(".", 1)[1]]
        if abs(v - ref) > tol * max(1.0, abs(ref)):
            raise AssertionError(f"{k}: baseline design gives {v!r}, the FMU's default is {ref!r}")


def mooring_setting(design: dict[str, Any] | None) -> dict[str, Any] | None:
    """What the design changes in the mooring, as plain data (None: the shipped table fits).

    ``{"target_N", "target_ratio", "fairlead_radius_m", "fairlead_z_m", "geometry": {...},
    "table": "scaled" | "new"}`` (``geometry``: the ``mooring_fmu.lines.hexagon_spec`` arguments)
    """
    from mooring_fmu.lines import hexagon_fairlead

    d, b = _design(design), _design(None)
    mp, mb = mass_properties(design), mass_properties(None)
    ratio = mp.mooring_target / mb.mooring_target
    r, z = hexagon_fairlead(d.l_s, d.w_xy, d.w_z, d.z_dr)
    rb, zb = hexagon_fairlead(b.l_s, b.w_xy, b.w_z, b.z_dr)
    moved = abs(r - rb) > 1e-9 or abs(z - zb) > 1e-9
    if not moved and abs(ratio - 1.0) <= 1e-12:
        return None
    return {
        "target_N": float(mp.mooring_target),
        "target_ratio": float(ratio),
        "fairlead_radius_m": float(r),
        "fairlead_z_m": float(z),
        "geometry": {
            "side_length": float(d.l_s),
            "pontoon_width": float(d.w_xy),
            "pontoon_height": float(d.w_z),
            "draft": float(d.z_dr),
        },
        "table": "new" if moved else "scaled",
    }


def design_coupling(
    design: dict[str, Any] | None, scenario: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Overrides for one design: ``{"parameters": {...turbine...}, "mooring": setting | None}``.

    ``scenario`` (TOML data) gives the wind speed and shear for the hub-height wind (see module
    docstring). ``parameters`` go into the scenario's ``[parameters]``; ``mooring`` is turned
    into ``mooring.table_file`` by :func:`mooring_table_file` when the case runs.
    """
    scenario = scenario or {}
    params = scenario.get("parameters", {})
    shear = float(params.get(f"{TURBINE}.wind_shear", 0.0))
    speed = scenario.get("wind", {}).get("speed", params.get(f"{TURBINE}.wind_speed"))
    return {
        "parameters": turbine_overrides(design, speed, shear),
        "mooring": mooring_setting(design),
    }


def _cache_dir() -> Path:
    return cache_dir("mooring")


def mooring_table_file(
    setting: dict[str, Any] | None, folder: Path | None = None, grid=None, workers: int = 1
) -> Path | None:
    """The mooring table of a :func:`mooring_setting` (None: the shipped one), cached on disk.

    A new table is a line table (``mooring_fmu.line_table``, ~20 s of MoorPy) unless ``grid``
    (``mooring_fmu.table.GridSpec``) asks for a 6-D pose table on that grid (tests use a small
    one); ``workers``: MoorPy processes of a pose table (1 on a study worker).
    """
    if setting is None:
        return None
    from mooring_fmu.lines import calibrated_hexagon_spec, line_data
    from mooring_fmu.table import DEFAULT_TABLE, generate_table, load_table, save_table

    folder = Path(folder) if folder is not None else _cache_dir()
    grid_desc = None if grid is None else [list(grid.half_range), list(grid.counts),
                                           grid.horizontal_power]  # fmt: skip
    shipped = hashlib.sha256(DEFAULT_TABLE.read_bytes()).hexdigest()[:16]
    key_data = {"v": 2, "setting": setting, "grid": grid_desc, "shipped": shipped}
    if setting["table"] == "scaled":
        key_data.pop("grid")
    key = hashlib.sha256(json.dumps(key_data, sort_keys=True).encode()).hexdigest()[:24]
    path = folder / f"mooring-{setting['table']}-{key}.h5"
    if path.is_file() and verify(path):  # a table edited by hand is made again
        return path
    k = float(setting["target_ratio"])
    if setting["table"] == "scaled":
        t = load_table(DEFAULT_TABLE).scaled(k)
        t.description += f" Loads and tensions scaled by {k:.9g} (pretension target of a design)."
        ls = dict(t.line_system)
        if "diameter_scale" in ls:
            ls["diameter_scale"] = ls["diameter_scale"] * math.sqrt(k)
        t.line_system = ls
    elif setting["table"] == "new":
        from mooring_fmu.line_table import generate_line_table

        target = line_data()["hexagon"]["mooring_target_N"] * k
        spec = calibrated_hexagon_spec(target, **setting["geometry"])
        if (
            abs(spec.fairlead_radius - setting["fairlead_radius_m"]) > 1e-9
            or abs(spec.fairlead_z - setting["fairlead_z_m"]) > 1e-9
        ):
            raise AssertionError("fairleads of the line spec differ from the setting's")
        t = generate_line_table(spec) if grid is None else generate_table(spec, grid, workers)
    else:
        raise ValueError(f"unknown mooring table kind {setting['table']!r}")
    return write_sealed(path, lambda tmp: save_table(t, tmp, dtype="float64"))


def fmu_parameter_names(fmu: str | Path) -> set[str]:
    """Names of the parameters in an FMU's model description."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    return {v.name for v in md.modelVariables if v.causality == "parameter"}


def check_names(overrides: dict[str, Any], fmus_dir: str | Path) -> None:
    """Raise KeyError if an override ``component.variable`` is not a parameter of its FMU."""
    names: dict[str, set[str]] = {}
    for full in overrides:
        comp, var = full.split(".", 1)
        if comp not in names:
            names[comp] = fmu_parameter_names(Path(fmus_dir) / f"{comp}.fmu")
        if var not in names[comp]:
            raise KeyError(f"{full}: no parameter {var!r} in {comp}.fmu")
