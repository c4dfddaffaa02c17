"""CLI subcommands of the master: ``run`` and ``summary``."""

from __future__ import annotations

import argparse
import sys


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from hexsim_common.errors import HexsimInputError
    from hydro_fmu.device.build import is_device_scenario
    from orchestrator.runner import resume_run, run_scenario
    from orchestrator.scenarios import load_scenario
    from orchestrator.summary import format_summary, summarize

    if args.resume:
        fixed = ("out", "checkpoint_every") + (() if args.scenario else ("duration", "dt"))
        for flag in fixed:
            if getattr(args, flag) is not None:
                said = "cannot change on --resume (the run's own is used)"
                raise HexsimInputError(f"--{flag.replace('_', '-')}", said)
        out = Path(args.resume)
        scenario = None
        if args.scenario:  # checked against the run's
            scenario = load_scenario(args.scenario, duration=args.duration, step=args.dt)
        label, total = out.stem, None
    elif not args.scenario:
        raise HexsimInputError("scenario", "give a scenario to run (or --resume FILE)")
    elif is_device_scenario(args.scenario):  # a device alone (rm3-regular, ...): HDF5 results
        from orchestrator.device_runs import run_device

        return run_device(args.scenario, args.fmus or "fmus", args.out)
    else:
        scenario = load_scenario(args.scenario, duration=args.duration, step=args.dt)
        out = Path(args.out or f"results/{scenario.name}.h5")
        label, total = scenario.name, round(scenario.duration, 6)
    bar = None
    if not args.no_progress and total is not None:
        from tqdm import tqdm

        bar = tqdm(total=total, unit="s", desc=label,
                   bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} s [{elapsed}<{remaining}]",
                   file=sys.stderr)  # fmt: skip
        last = [scenario.start]

        def progress(t: float) -> None:
            bar.update(t - last[0])
            last[0] = t

    try:
        if args.resume:
            outcome = resume_run(out, scenario=scenario, workers=args.workers)
        else:
            outcome = run_scenario(
                scenario, out, fmus_dir=args.fmus, progress=progress if bar else None,
                force=args.force, checkpoint_every=args.checkpoint_every,
                keep_checkpoints=args.keep_checkpoints, workers=args.workers,
            )  # fmt: skip
    except KeyboardInterrupt as exc:
        if bar:
            bar.close()
        print(f"hexsim run: interrupted; {out} is readable and marked incomplete", file=sys.stderr)
        return 143 if "SIGTERM" in str(exc) else 130
    if bar:
        bar.close()
    print(format_summary(summarize(out)))
    print(f"results: {out}")
    if outcome.error is not None:
        print(f"hexsim run: stopped early: {outcome.error}", file=sys.stderr)
        return 1
    return 0


def _workers(text: str) -> int | str:
    """``--workers``: "auto" or an integer >= 0 (argparse shows the error with the flag)."""
    from orchestrator.cosim.settings import check_workers

    value: int | str = text if text == "auto" else int(text) if text.isdigit() else text
    problem = check_workers(value, "--workers")
    if problem is not None:
        raise argparse.ArgumentTypeError(problem.problem)
    return value


def _summary(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from hexsim_common.errors import HexsimInputError
    from orchestrator.results import is_result_file
    from orchestrator.summary import format_summary, summarize

    if not Path(args.file).is_file():
        raise HexsimInputError(args.file, "no such result file")
    if not is_result_file(args.file):
        raise HexsimInputError(args.file, "not a hexsim result file (HDF5 with /timeseries)")
    s = summarize(args.file)
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        print(format_summary(s))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a coupled scenario (built-in name or TOML file)")
    p.add_argument(
        "scenario",
        nargs="?",
        help="still-water, baseline-0deg, baseline-60deg, a device scenario (rm3-regular, "
        "oswec-regular), or a TOML file (with --resume: optional, checked against the run's)",
    )
    p.add_argument("--out", help="result HDF5 file (default: results/<scenario>.h5)")
    p.add_argument("--duration", type=float, help="override the duration [s]")
    p.add_argument("--dt", type=float, help="override the communication step [s]")
    p.add_argument("--fmus", help="folder of the built FMUs and hexplatform.ssp (default: fmus)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--force", action="store_true", help="replace --out even if it is not a hexsim result"
    )
    p.add_argument("--checkpoint-every", type=float, metavar="SECONDS",
                   help="save the system's state in the result file every SECONDS of simulated "
                        "time (and on Ctrl-C/SIGTERM), for --resume")  # fmt: skip
    p.add_argument("--keep-checkpoints", type=int, default=2, metavar="N",
                   help="newest checkpoints kept in the file (default 2)")  # fmt: skip
    p.add_argument("--workers", type=_workers, metavar="N",
                   help="processes stepping FMUs at once, the master's included: 0 or 1 serial, "
                        "N >= 2 parallel (same results), auto: "
                        "Gauss-Seidel serial; Jacobi on the CPUs other processes leave idle, "
                        "for runs of 15000 steps or more "
                        "(orchestrator.cosim.settings.AUTO_WORKERS_MIN_STEPS)")  # fmt: skip
    p.add_argument("--resume", metavar="FILE",
                   help="continue the stopped run of FILE from its newest checkpoint")  # fmt: skip
    p.set_defaults(func=_run)

    p = sub.add_parser("summary", help="summarise a result file")
    p.add_argument("file", help="result HDF5 file")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_summary)
