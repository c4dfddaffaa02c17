"""FMI runtime benchmarks: per-call costs, and where each FMU's step time goes in the baseline.

    python tests/benchmarks/bench_fmi_runtime.py [--duration 100] [--skip-coupled] [--ecos 600]
        [--runtime-before OLD.so] [--skip-trivial]

1. A trivial FMU (12 Real inputs, 18 Real outputs, empty step) built twice — with hexsim's runtime
   and with pythonfmu 0.7's export library (and with ``--runtime-before``, an earlier build of
   hexsim's runtime, e.g. ``git show <commit>:fmu_packaging/runtime/binaries/linux64/...so``) —
   called through raw ctypes: microseconds per fmi2SetReal(12), fmi2GetReal(18), fmi2DoStep; and
   through the calls the master makes (``FmuInstance.set_real/do_step/get_real``: for hexsim's
   runtime its ``hexsim_fmi2_host_calls``, no ctypes); all in one run.
2. The coupled baseline (baseline-0deg, Jacobi, h = 0.02 s) in this process, with timers put
   around the master's three calls (set, step, get), each slave's ``do_step`` and its model's own
   step, one level at a time (in turn every 50 steps: no timer inside another): per FMU per step,
   the FMI calls as the master makes them, the slave's Python do_step, and the model; overhead =
   FMI - model. Medians over the steps (means below them: they include the periodic costs and
   the preemptions of a busy machine), less a timer's own window (measured on an empty function
   in the same run); and, as a fourth level, the master's own per-FMU methods (``_advance``:
   set and step, ``_get``): its Python around the three calls too, minus the model.
   Runs on an earlier tree too (a copy of this file there: its master's ctypes calls, its
   mooring interpolator's ``__call__``).
3. ``--ecos T [--before OLD.ssp]``: the same .ssp for T s in hexsim's master and in ecos's CLI
   (and an earlier build's .ssp in the same master), wall times of child processes.
4. ``--before OLD.ssp``: baseline-0deg (waves, wind) for 600 s on the earlier build's FMUs and on
   fmus/, alternating, in child processes: wall and CPU time (e.g. OLD = the FMUs of the branch
   point, built with ``git archive <commit> | tar -x -C /tmp/base`` and ``hexsim build-fmus``).
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import sys
import tempfile
import time
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

TRIVIAL = '''
from hexsim_common.fmi_slave import HexsimSlave


class HexsimTrivial(HexsimSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for i in range(12):
            self.declare(f"u{i}", "input", 0.0)
        for i in range(18):
            self.declare(f"y{i}", "output", 0.0)

    def step(self, t, dt):
        pass
'''


def _trivial_fmus(tmp: Path, runtime_before: Path | None = None) -> dict[str, Path]:
    from pythonfmu.builder import HERE as PYTHONFMU

    from fmu_packaging.builder import build_fmu

    pkg = tmp / "trivial_fmu"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "trivial_slave.py").write_text(TRIVIAL)
    ours = build_fmu("trivial_fmu", "trivial_slave", tmp / "ours" / "trivial.fmu", (), root=tmp)
    found = {"pythonfmu 0.7 export library": PYTHONFMU / "resources" / "binaries" / "linux64"
             / "libpythonfmu-export.so"}  # fmt: skip
    if runtime_before is not None:
        found["hexsim runtime before"] = runtime_before
    fmus = {}
    for k, (label, lib) in enumerate(found.items()):
        fmus[label] = other = tmp / f"other{k}" / "trivial.fmu"
        other.parent.mkdir()
        with zipfile.ZipFile(ours) as zin, zipfile.ZipFile(other, "w") as zout:
            for info in zin.infolist():
                if info.filename.startswith("binaries/linux64/"):
                    zout.write(lib, info.filename)
                elif not info.filename.startswith("binaries/"):
                    zout.writestr(info, zin.read(info))
    fmus["hexsim runtime"] = ours
    return fmus


def _per_call(fmu: Path, n: int = 20000) -> dict[str, float]:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    d = extract(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=f"trivial{id(fmu)}")  # fmt: skip
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    uvr = (ctypes.c_uint * 12)(*[vr[f"u{i}"] for i in range(12)])
    yvr = (ctypes.c_uint * 18)(*[vr[f"y{i}"] for i in range(18)])
    u, y = (ctypes.c_double * 12)(*range(12)), (ctypes.c_double * 18)()
    dll, c = s.dll, s.component
    f_set, f_get, f_step = dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep
    f_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    calls = {"fmi2SetReal(12)": lambda: f_set(c, uvr, 12, u),
             "fmi2GetReal(18)": lambda: f_get(c, yvr, 18, y),
             "fmi2DoStep": lambda: f_step(c, 0.0, 0.01, 1)}  # fmt: skip
    host = getattr(ctypes.PyDLL(dll._name, handle=dll._handle), "hexsim_fmi2_host_calls", None)
    if host is not None:  # the master's calls (orchestrator.cosim.instance.FmuInstance)
        p_vr, p_dbl = ctypes.POINTER(ctypes.c_uint), ctypes.POINTER(ctypes.c_double)
        host.argtypes = [ctypes.c_void_p, p_vr, ctypes.c_size_t, p_dbl, ctypes.c_void_p,
                         ctypes.c_void_p, p_vr, ctypes.c_size_t, p_dbl]  # fmt: skip
        host.restype = ctypes.py_object
        h_set, h_step, h_get = host(c, uvr, 12, u, None, None, yvr, 18, y)
        calls.update({"master set_real": h_set, "master get_real": h_get,
                      "master do_step": lambda: h_step(0.0, 0.01)})  # fmt: skip
    out = {}
    for name, call in calls.items():
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            for _ in range(n):
                call()
            best = min(best, (time.perf_counter() - t0) / n)
        out[name] = best
    t0 = time.perf_counter()
    for _ in range(n):
        pass
    loop = (time.perf_counter() - t0) / n
    return {k: (v - loop) * 1e6 for k, v in out.items()}


def bench_calls(runtime_before: Path | None = None) -> dict[str, dict[str, float]]:
    print("== trivial FMU (12 in, 18 out, empty step), us per call (best of 3): raw ctypes, and "
          "the master's calls")  # fmt: skip
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, fmu in _trivial_fmus(Path(tmp), runtime_before).items():
            res[label] = r = _per_call(fmu)
            raw = {k: v for k, v in r.items() if k.startswith("fmi2")}
            print(f"  {label:30s}: " + ", ".join(f"{k} {v:5.2f}" for k, v in raw.items())
                  + f"; per step {sum(raw.values()):5.2f}")  # fmt: skip
            master = {k: v for k, v in r.items() if k.startswith("master")}
            if master:
                print(f"  {'':30s}  " + ", ".join(f"{k} {v:5.2f}" for k, v in master.items())
                      + f"; per step {sum(master.values()):5.2f}")  # fmt: skip
    a, b = res["pythonfmu 0.7 export library"], res["hexsim runtime"]
    ra = sum(v for k, v in a.items() if k.startswith("fmi2"))
    rb = sum(v for k, v in b.items() if k.startswith("fmi2"))
    print(f"  per step through raw ctypes: {ra / rb:.1f}x faster with hexsim's runtime")
    return res


# -- coupled baseline --------------------------------------------------------------------------
class _Timer:
    """Callable wrapper recording each call's duration (medians resist a busy machine)."""

    def __init__(self, fn):
        self.fn, self.times = fn, []

    def __call__(self, *a):
        t0 = time.perf_counter()
        try:
            return self.fn(*a)
        finally:
            self.times.append(time.perf_counter() - t0)

    def median_us(self) -> float:
        import statistics

        return 1e6 * statistics.median(self.times) if self.times else 0.0

    def mean_us(self) -> float:
        return 1e6 * sum(self.times) / len(self.times) if self.times else 0.0

    def __getattr__(self, name):  # e.g. the mooring interpolator's .table
        return getattr(self.fn, name)


# the model's own step, from the slave (alternatives: this tree's layout, then earlier ones')
_MODEL = {"HexsimHydro": ("_dyn.step",), "HexsimTurbine": ("model.step",),
          "HexsimMooring": ("model._interp.values", "model._interp")}  # fmt: skip
_NAMES = {"hydro": "HexsimHydro", "turbine": "HexsimTurbine", "mooring": "HexsimMooring"}


def _master_calls(inst) -> tuple[str, str, str]:
    """The instance attributes the master calls per step: set, step, get (FmuInstance's
    ``set_real/do_step/get_real``; before them, its raw ctypes functions ``f_set/f_step/f_get``)."""
    if hasattr(inst, "set_real"):
        return ("set_real", "do_step", "get_real")
    return ("f_set", "f_step", "f_get")


def _slaves() -> dict[str, object]:
    found = {}
    for obj in gc.get_objects():
        name = type(obj).__name__
        if name in _MODEL and any(c.__name__ == "HexsimSlave" for c in type(obj).__mro__):
            found[name] = obj
    return found


def _per_instance_timer(method, master, times: dict[str, list[float]]):
    """``master.<method>(inst, ...)`` timed, the durations kept per instance name."""

    def timed(inst, *a):
        t0 = time.perf_counter()
        try:
            return method(master, inst, *a)
        finally:
            times.setdefault(inst.name, []).append(time.perf_counter() - t0)

    return timed


def _window_bias(n: int = 20000) -> float:
    """Median window of a _Timer around an empty function of two arguments, us: what each timed
    figure holds beyond the call it times (two clock reads and the call of the wrapped)."""

    def empty(a, b):
        pass

    timed = _Timer(empty)
    for _ in range(n):
        timed(0.0, 0.02)
    return timed.median_us()


def _model_function(slave, name: str) -> tuple[object, str]:
    """(owner, attribute) of the slave's model step (this tree's or an earlier one's layout)."""
    for path in _MODEL[name]:
        *owners, fn = path.split(".")
        owner = slave
        try:
            for attr in owners:
                owner = getattr(owner, attr)
            getattr(owner, fn)
        except AttributeError:
            continue
        return owner, fn
    raise AttributeError(f"{name}: none of {_MODEL[name]}")


def bench_coupled(duration: float) -> None:
    from orchestrator.cosim import Master
    from orchestrator.cosim.ssp import read_ssp
    from orchestrator.runner import settings_for
    from orchestrator.scenarios import load_scenario

    print(f"== coupled baseline-0deg, {duration:g} s at h = 0.02 s (Jacobi), in this process: "
          "us per FMU per step")  # fmt: skip
    ssp = ROOT / "fmus" / "hexplatform.ssp"
    if not ssp.is_file():
        print("  fmus/hexplatform.ssp missing: run `hexsim build-fmus`")
        return
    s = load_scenario("baseline-0deg", duration=duration)
    # per component: the three FMI calls, the slave's do_step, the model's step; each a list of
    # (owner, attribute, original, timer). Timed one level at a time, in turn every 50 steps, so
    # that no timer sits inside another (the first 50 steps untimed).
    levels: dict[str, list[list[tuple]]] = {}
    turn = [0]
    per_inst: dict[str, dict[str, list[float]]] = {"_advance": {}, "_get": {}}  # 4th level

    with tempfile.TemporaryDirectory() as w:
        desc = read_ssp(ssp, w)
        settings = settings_for(s)
        settings.workers = 1  # every slave in this process, where the timers are
        master = Master(desc, settings, s.start_values())

        def rotate(t: float) -> None:
            if not levels:
                slaves = _slaves()
                for inst in master.instances:
                    calls = _master_calls(inst)
                    levels[inst.name] = [[(inst, f, getattr(inst, f)) for f in calls]]
                    slave = slaves.get(_NAMES.get(inst.name, ""))
                    if slave is not None:
                        owner, fn = _model_function(slave, _NAMES[inst.name])
                        levels[inst.name] += [[(slave, "do_step", slave.do_step)],
                                              [(owner, fn, getattr(owner, fn))]]  # fmt: skip
                for comp, lv in levels.items():
                    levels[comp] = [[(o, a, f, _Timer(f)) for o, a, f in level] for level in lv]
            for lv in levels.values():  # 3 levels timed in turn, then the master's methods
                for k, level in enumerate(lv):
                    for owner, attr, original, timer in level:
                        setattr(owner, attr, timer if k == turn[0] % 4 else original)
            for name, times in per_inst.items():  # the master's own per-FMU methods
                if turn[0] % 4 == 3:
                    setattr(master, name, _per_instance_timer(getattr(type(master), name),
                                                              master, times))  # fmt: skip
                else:
                    master.__dict__.pop(name, None)
            turn[0] += 1

        with master:
            master.run(progress=rotate, progress_every=50)
            wall = master.wall_time_s
    bias = _window_bias()
    print(f"  wall {wall:.2f} s for {duration:g} s ({duration / wall:.0f}x real time); medians, "
          f"each one timer's window (its bias, {bias:.2f} us, taken out below)")  # fmt: skip
    for comp, lv in levels.items():
        if len(lv) < 3:
            continue
        (c_set, c_step, c_get), (p,), (m,) = ([t.median_us() - bias for *_, t in level]
                                              for level in lv)  # fmt: skip
        f = c_set + c_step + c_get
        print(f"  {comp:8s}: FMI calls {f:6.1f} (set {c_set:4.1f}, step {c_step:6.1f}, get "
              f"{c_get:4.1f}) = calls+runtime {f - p:5.1f} + slave do_step {p:6.1f} (model "
              f"{m:6.1f} + slave code {p - m:5.1f}); overhead FMI - model {f - m:5.1f}"
              )  # fmt: skip
        (fm,), (pm,), (mm,) = ([sum(t.mean_us() - bias for *_, t in level)] for level in lv)
        print(f"  {'':8s}  means: FMI calls {fm:6.1f}, slave do_step {pm:6.1f}, model "
              f"{mm:6.1f}; overhead FMI - model {fm - mm:5.1f}")  # fmt: skip
        if comp in per_inst["_advance"]:
            import statistics

            adv, get = (1e6 * statistics.median(per_inst[k][comp]) - bias
                        for k in ("_advance", "_get"))  # fmt: skip
            print(f"  {'':8s}  the master's per-FMU methods (median): _advance {adv:6.1f} + _get "
                  f"{get:4.1f} = {adv + get:6.1f}; minus the model {adv + get - m:5.1f}"
                  )  # fmt: skip


def _master_wall(ssp: Path, duration: float) -> float:
    """Wall time of hexsim's master on ``ssp`` in a child process (its own interpreter)."""
    import subprocess

    code = (f"import sys, time; sys.path.insert(0, {str(ROOT)!r}); "
            "from tests.runtime.ecos_run import run_master; t0 = time.perf_counter(); "
            f"run_master(__import__('pathlib').Path({str(ssp)!r}), {duration!r}, 0.02); "
            "print(time.perf_counter() - t0)")  # fmt: skip
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    return float(p.stdout.split()[-1]) if p.returncode == 0 else float("nan")


def bench_vs_ecos(duration: float, before: Path | None = None) -> None:
    """The same .ssp (FMU defaults) for ``duration`` s at 0.02 s: hexsim's master (child
    process, recording every output) and ecos's CLI (child process, CSV of every variable);
    ``before``: the .ssp of another build (e.g. of the main branch) in the same master."""
    from tests.runtime.ecos_run import ecos_binary, run_ecos

    ssp = ROOT / "fmus" / "hexplatform.ssp"
    print(f"== fmus/hexplatform.ssp, {duration:g} s at h = 0.02 s: hexsim master vs ecos CLI")
    if ecos_binary() is None or not ssp.is_file():
        print("  skipped: needs ecos (pip install ecospy; libtbb12) and fmus/hexplatform.ssp")
        return
    if before is not None:
        old = _master_wall(before, duration)
    ours = _master_wall(ssp, duration)
    with tempfile.TemporaryDirectory() as w:
        t0 = time.perf_counter()
        df, p = run_ecos(ssp, duration, 0.02, Path(w))
        theirs = time.perf_counter() - t0
    ok = "" if p.returncode == 0 else f" (ecos failed: {p.returncode})"
    if before is not None:
        print(f"  before ({before}): hexsim master {old:.2f} s wall ({duration / old:.0f}x real "
              f"time); now / before = {ours / old:.2f}")  # fmt: skip
    print(f"  hexsim master {ours:.2f} s wall ({duration / ours:.0f}x real time, incl. start and "
          f"initialisation); ecos {theirs:.2f} s wall{ok} -> hexsim / ecos = {ours / theirs:.2f}"
          )  # fmt: skip


_SCENARIO_CHILD = """
import json, sys, time
sys.path.insert(0, {root!r})
from orchestrator.runner import run_scenario
from orchestrator.scenarios import load_scenario
s = load_scenario("baseline-0deg", duration={duration!r})
c0 = time.process_time()
o = run_scenario(s, {out!r}, system={ssp!r})
print(json.dumps({{"wall": o.wall_time_s, "cpu": time.process_time() - c0,
                  "fmu": o.fmu_time_s, "complete": o.complete}}))
"""


def bench_baseline_before_after(before: Path, duration: float = 600.0, rounds: int = 2) -> None:
    """baseline-0deg (waves, wind) through this branch's master on an earlier build's .ssp and
    on fmus/hexplatform.ssp, alternating, each in a child process: wall and CPU time."""
    import json
    import subprocess

    print(f"== baseline-0deg {duration:g} s at h = 0.02 s: earlier build vs now (alternating)")
    res: dict[str, list[dict]] = {"before": [], "now": []}
    with tempfile.TemporaryDirectory() as w:
        for _ in range(rounds):
            for label, ssp in (("before", before), ("now", ROOT / "fmus" / "hexplatform.ssp")):
                code = _SCENARIO_CHILD.format(root=str(ROOT), duration=duration,
                                              out=f"{w}/{label}.h5", ssp=str(ssp))  # fmt: skip
                p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
                if p.returncode == 0:
                    res[label].append(json.loads(p.stdout.splitlines()[-1]))
    for label, runs in res.items():
        for r in runs:
            fmu = ", ".join(f"{k} {v:.2f}" for k, v in r["fmu"].items())
            print(f"  {label:6s}: wall {r['wall']:6.2f} s ({duration / r['wall']:.0f}x real time), "
                  f"CPU {r['cpu']:6.2f} s; FMU calls {fmu} s")  # fmt: skip
    if res["before"] and res["now"]:
        wb = sum(r["wall"] for r in res["before"]) / len(res["before"])
        wn = sum(r["wall"] for r in res["now"]) / len(res["now"])
        cb = sum(r["cpu"] for r in res["before"]) / len(res["before"])
        cn = sum(r["cpu"] for r in res["now"]) / len(res["now"])
        print(f"  now / before: wall {wn / wb:.2f}, CPU {cn / cb:.2f}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=100.0, help="coupled run length [s]")
    p.add_argument("--skip-coupled", action="store_true")
    p.add_argument("--skip-trivial", action="store_true", help="no per-call figures (part 1)")
    p.add_argument("--ecos", type=float, default=0.0, metavar="SECONDS",
                   help="also compare with ecos on the .ssp for this long (e.g. 600)")  # fmt: skip
    p.add_argument("--before", type=Path,
                   help="an earlier build's .ssp: baseline-0deg before/after (and --ecos)")
    p.add_argument("--runtime-before", type=Path, metavar="OLD.so",
                   help="an earlier build of hexsim's runtime library for the trivial FMU too")
    a = p.parse_args()
    if not a.skip_trivial:
        bench_calls(a.runtime_before)
    if not a.skip_coupled:
        bench_coupled(a.duration)
    if a.ecos:
        bench_vs_ecos(a.ecos, a.before)
    if a.before:
        bench_baseline_before_after(a.before)


if __name__ == "__main__":
    main()
