"""Study ``stability``: the platform model's four hydrostatic stability studies on the engine.

(a) flap 1 at 60°, flaps 2 and 3 swept −60..60°, slurry and water ballast (GM maps);
(b) platform pitch −60..60° with upright flaps (GM and waterplane area);
(c) 61 pitch angles × 5³ flap orientations (mean ± std of GM and waterplane area);
(d) the design's minimum GM over N random flap orientations within ±45°;
(walls) the shell wall thickness 1-8 cm against z_G - z_B, GM and the stable range of (a) (the
paper gives no thickness, only that the CG lies above the CB, which the default 3 cm walls give:
see ``hydro_fmu.design.platform``).
Each is one case running ``hydro_fmu.design.stability.study_<x>`` (its CSV, PNG and summary go to
``<out>/files/``), so the four run in parallel and a rerun skips the finished ones.

``hexsim study stability [--design FILE] [--n 1000] [--workers N] [--out DIR]``
"""

from __future__ import annotations

import argparse
import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from orchestrator.studies.engine import Case

STUDY = "stability"
PARTS = ("a", "b", "c", "d", "walls")


def stability_cases(design: dict | None = None, n: int = 1000, seed: int = 0) -> list[Case]:
    cases = []
    for part in PARTS:
        inputs: dict[str, Any] = {"part": part, "design": design}
        if part == "d":
            inputs.update(n=n, seed=seed, limit_deg=45.0)
        cases.append(Case(STUDY, inputs, label=f"study ({part})"))
    return cases


def _flat(prefix: str, d: Any, out: dict[str, Any]) -> None:
    if isinstance(d, dict):
        for k, v in d.items():
            _flat(f"{prefix}.{k}" if prefix else k, v, out)
    elif isinstance(d, (int, float, str, bool)) or (
        isinstance(d, list) and all(isinstance(x, (int, float)) for x in d)
    ):
        out[prefix] = d


def stability_case(inputs: dict[str, Any], files: str | None = None) -> dict[str, Any]:
    """Run one of the four studies; its summary as flat outputs (files written to ``files``)."""
    from hydro_fmu.design import stability as st
    from orchestrator.studies.statics import make_design

    design = make_design(inputs.get("design"))
    part = inputs["part"]
    out_dir = Path(files) if files else None
    if part == "d":
        summary = st.study_d(
            design, out_dir, n=inputs["n"], seed=inputs["seed"], limit_deg=inputs["limit_deg"]
        )
    elif part == "walls":
        walls = tuple(inputs.get("thicknesses_m", st.WALL_THICKNESSES_M))
        summary = st.wall_thickness_sensitivity(design, out_dir, thicknesses_m=walls)
        summary.pop("table")  # in study_walls.csv and the report's table
    else:
        summary = getattr(st, f"study_{part}")(design, out_dir)
    flat: dict[str, Any] = {}
    _flat("", summary, flat)
    return flat


def post(table, out: Path) -> dict[str, Any]:
    """The paper's figures beside ours (from the four summaries); figures are the studies' own."""
    import json

    from hexsim_common.published import published

    files = Path(out) / "files"
    derived: dict[str, Any] = {"published": dict(published()["stability"])}

    def summary(part: str) -> dict:
        p = files / f"study_{part}_summary.json"
        return json.loads(p.read_text()) if p.exists() else {}

    a, b, c, d, walls = (summary(p) for p in PARTS)
    for kind in ("slurry", "water"):
        v = a.get("cases", {}).get(kind, {}).get("stable_flap_range_deg")
        if v is not None:
            derived[f"{kind}_stable_flap_range_deg"] = v
    if b:
        derived["platform_pitch_unstable_below_deg"] = b.get("unstable_below_deg")
        derived["platform_pitch_unstable_above_deg"] = b.get("unstable_above_deg")
    if c and c.get("stable_pitch_mean_gm_deg"):
        lo, hi = c["stable_pitch_mean_gm_deg"]
        derived["parametric_stable_range_deg"] = min(-lo, hi)
        derived["parametric_stable_interval_deg"] = [lo, hi]
    if d:
        derived["min_gm_random_flaps_m"] = d.get("min_gm_m")
    if walls:
        derived["cg_above_cb_m"] = walls.get("cg_above_cb_at_design_m")
        derived["cg_equals_cb_wall_m"] = walls.get("cg_equals_cb_wall_m")
        derived["inline_tables"] = [walls_table(files / "study_walls.csv", walls)]
    derived["figures"] = [
        f"files/study_{p}.png" for p in PARTS if (files / f"study_{p}.png").exists()
    ]
    return derived


def walls_table(csv: Path, walls: dict[str, Any]) -> dict[str, Any]:
    """The report's table of the wall-thickness sweep, its title saying how the default was
    chosen."""
    import numpy as np

    t = np.genfromtxt(csv, delimiter=",", names=True)
    wall = walls.get("design_wall_m", [float("nan")])[0]
    cross = walls.get("cg_equals_cb_wall_m", float("nan"))
    title = (
        f"Shell wall thickness (the paper gives none): this design's {100 * wall:g} cm puts the "
        f"system CG {walls.get('cg_above_cb_at_design_m', float('nan')):+.2f} m above the CB "
        f"(the paper states it lies above: CG = CB at {100 * cross:.2f} cm; 3 cm, the smallest "
        "whole-centimetre plate with the CG above, is the default by that statement). 6 cm "
        "would give the paper's ±40° slurry "
        "range of study (a) but nearly triples the flaps' inertia about their hinges: the paper "
        "preset's flap-pitch at θ1 = +55° (−4.2°) leaves the paper's −5.24° by 1°, its WEC "
        "power falls to 0.37 MW (3 cm: 0.44, paper 0.51). Stable range, z_G − z_B and GM "
        "against the wall (platform and flaps alike)"
    )
    head = ["wall [cm]", "z_G − z_B [m]", "GM upright [m]", "stable flap range (a) [±deg]",
            "min GM (d) [m]"]  # fmt: skip
    rows = [
        [f"{100 * r['wall_m']:g}", f"{r['cg_above_cb_m']:+.2f}", f"{r['gm_long_upright_m']:.2f}",
         f"{r['stable_flap_range_deg']:g}", f"{r['min_gm_random_flaps_m']:.2f}"]
        for r in np.atleast_1d(t)
    ]  # fmt: skip
    return {"title": title, "head": head, "rows": rows}


def main(argv: Sequence[str] | None = None) -> int:
    """``hexsim study stability``."""
    from orchestrator.studies.options import add_engine_options, run_and_aggregate

    p = argparse.ArgumentParser(prog=f"hexsim study {STUDY}", description=__doc__.split("\n")[0])
    p.add_argument("--design", help="design TOML (default: baseline)")
    p.add_argument("--n", type=int, default=1000, help="random flap orientations of study (d)")
    p.add_argument("--seed", type=int, default=0)
    add_engine_options(p, default_out=f"results/{STUDY}")
    args = p.parse_args(argv)
    if args.post_only:
        from orchestrator.studies.options import post_only

        return post_only(STUDY, args, post)
    design = None
    if args.design:
        from orchestrator.studies.statics import design_dict

        design = design_dict(args.design)
    files = Path(args.out).resolve() / "files"
    files.mkdir(parents=True, exist_ok=True)
    func = functools.partial(stability_case, files=str(files))
    run, _ = run_and_aggregate(
        STUDY, stability_cases(design, args.n, args.seed), func, args, vars(args), post=post
    )
    return 1 if run.failed else 0
