"""Sweep engine: a study is a list of cases, each run once as a Dask task and stored on its own.

A :class:`Case` holds plain, TOML-able inputs (scenario, design, overrides, run settings) and is
keyed by a SHA-256 of their canonical JSON plus the study name and the software version, so the
same inputs always map to the same result file and a changed input is a new case.

:func:`run_study` runs the cases that are not done yet on a ``dask.distributed`` cluster — a
``LocalCluster`` on 127.0.0.1 with one single-threaded worker process per core by default, or an
existing scheduler — and writes each result as soon as it arrives:

- ``<out>/cases/<key>.h5``: inputs, outputs, software version, ``complete`` flag. Written to a
  temporary name and renamed, so a case is done iff its file exists and is marked complete; a
  study interrupted at any point resumes with only the missing cases.
- ``<out>/cases/<key>.error.json``: the error of a failing case (type, message, traceback); the
  other cases continue. A failed case is tried again on the next run.

:func:`aggregate` then builds one table per study (``<study>.csv`` and, with pyarrow,
``<study>.parquet``), one row per case sorted by case key, so that it is byte-identical whatever
the order in which cases finished or how many runs it took. Nothing here uses pickle for files
(Dask's own transport between processes is the only serialisation of Python objects).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from hexsim_common.errors import HexsimInputError
from hexsim_common.logs import get_logger

log = get_logger("studies.engine")

CASE_FORMAT = "hexsim-study-case-1"
# outputs that measure the run, not the case: kept out of the (byte-identical) study table,
# in ``<study>-timing.csv`` beside it
TIMING_OUTPUTS = ("wall_time_s", "realtime_factor")
CaseFunction = Callable[[dict[str, Any]], Mapping[str, Any]]
MAX_EXPANDED = 12  # list/array outputs up to this length get one table column per element


# the models; the master's code is covered by the system id of coupled cases (the SSP's hash),
# the studies' own code (case generators, post-processing) is not: pin or clear results by hand
SOURCE_PACKAGES = ("hexsim_common", "hydro_fmu", "turbine_fmu", "mooring_fmu")


@functools.cache
def software_version() -> str:
    """Version string part of every case key: the distribution version and, in a source
    checkout, a fingerprint of the model packages' sources and data (so results of another
    model are never mixed into a study: edit the model and its cases run again).
    ``HEXSIM_CODE_VERSION`` in the environment replaces it (to pin a study by hand)."""
    pinned = os.environ.get("HEXSIM_CODE_VERSION")
    if pinned:
        return pinned
    try:
        from importlib.metadata import version

        text = f"hexsim {version('hexsim')}"
    except Exception:  # pragma: no cover - not installed
        text = "hexsim unknown"
    root = Path(__file__).resolve().parents[2]
    if (root / "pyproject.toml").is_file():
        h = hashlib.sha256()
        for pkg in SOURCE_PACKAGES:
            for p in sorted((root / pkg).rglob("*")):
                if p.suffix in (".py", ".toml", ".csv") and "__pycache__" not in p.parts:
                    h.update(p.relative_to(root).as_posix().encode())
                    h.update(p.read_bytes())
        text += f"+src.{h.hexdigest()[:12]}"
    return text


def _plain(obj: Any, where: str = "inputs") -> Any:
    """Convert ``obj`` to plain JSON data (dict/list/str/int/float/bool/None), refusing the rest."""
    if isinstance(obj, Mapping):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise HexsimInputError(f"{where}.{k!r}", "keys must be strings")
            out[k] = _plain(v, f"{where}.{k}")
        return out
    if isinstance(obj, (list, tuple)):
        return [_plain(v, f"{where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        return [_plain(v, f"{where}[{i}]") for i, v in enumerate(obj.tolist())]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if not math.isfinite(x):
            raise HexsimInputError(where, f"must be finite, got {x}")
        return x
    if obj is None or isinstance(obj, str):
        return obj
    raise HexsimInputError(where, f"must be plain data (TOML-able), got {type(obj).__name__}")


def canonical_json(obj: Any) -> str:
    """Canonical JSON of plain data: sorted keys, no spaces, shortest float repr."""
    return json.dumps(_plain(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


@dataclass(frozen=True)
class Case:
    """One independent run of a study: plain inputs and a human-readable label."""

    study: str
    inputs: dict[str, Any]
    label: str = ""
    version: str = field(default_factory=software_version)

    @property
    def key(self) -> str:
        """Stable hash of study, inputs and software version (24 hex digits)."""
        text = canonical_json({"study": self.study, "inputs": self.inputs, "version": self.version})
        return hashlib.sha256(text.encode()).hexdigest()[:24]


@dataclass
class StudyRun:
    """What :func:`run_study` did."""

    study: str
    out: Path
    n_cases: int
    skipped: list[str] = field(default_factory=list)
    ran: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    wall_time_s: float = 0.0

    @property
    def n_ok(self) -> int:
        return self.n_cases - len(self.failed)


# ------------------------------------------------------------------------------ case files
def case_dir(out: str | Path) -> Path:
    return Path(out) / "cases"


def result_path(out: str | Path, key: str) -> Path:
    return case_dir(out) / f"{key}.h5"


def error_path(out: str | Path, key: str) -> Path:
    return case_dir(out) / f"{key}.error.json"


def _content_digest(f: h5py.File) -> str:
    """SHA-256 of what a case file says: its key, inputs and every output (names, types, values)."""
    h = hashlib.sha256()
    for k in ("key", "inputs_json"):
        h.update(f"{k}={f.attrs.get(k, '')}\n".encode())
    g = f["outputs"]
    for name in sorted(g):
        arr = np.ascontiguousarray(g[name][()])
        h.update(f"{name}:{arr.dtype.str}:{arr.shape}\n".encode())
        h.update(arr.tobytes())
    for name in sorted(g.attrs):
        h.update(f"{name}={g.attrs[name]}\n".encode())
    return h.hexdigest()


def is_done(out: str | Path, key: str) -> bool:
    """True iff the case's result file exists, opens, is marked complete and matches its content
    hash (a file edited by hand is not done: a warning, and the case runs again)."""
    path = result_path(out, key)
    if not path.exists():
        return False
    try:
        with h5py.File(path, "r") as f:
            if not f.attrs.get("complete", False):
                return False
            if f.attrs.get("content_sha256", "") != _content_digest(f):
                log.warning("case file %s does not match its content hash: run again", path)
                return False
            return True
    except (OSError, KeyError):
        return False


def _atomic_write(path: Path, writer: Callable[[Path], None]) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        writer(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_result(out: str | Path, case: Case, outputs: Mapping[str, Any], meta: Mapping) -> Path:
    """Write a case's outputs atomically as ``cases/<key>.h5`` (complete flag set last)."""
    path = result_path(out, case.key)
    path.parent.mkdir(parents=True, exist_ok=True)

    def writer(tmp: Path) -> None:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = CASE_FORMAT
            f.attrs["study"] = case.study
            f.attrs["key"] = case.key
            f.attrs["label"] = case.label
            f.attrs["version"] = case.version
            f.attrs["inputs_json"] = canonical_json(case.inputs)
            for k, v in meta.items():
                f.attrs[k] = v
            g = f.create_group("outputs")
            for name, value in outputs.items():
                if isinstance(value, str):
                    g.attrs[name] = value
                elif value is None:
                    g.attrs[name] = "null"
                else:
                    arr = np.asarray(value)
                    if arr.dtype == object:  # e.g. [1.0, None]: None -> NaN
                        try:
                            arr = np.asarray(value, dtype=float)
                        except (TypeError, ValueError):
                            pass
                    if arr.dtype.kind not in "biuf":
                        raise HexsimInputError(f"output {name}", f"not numeric: {arr.dtype}")
                    g.create_dataset(name, data=arr, compression="gzip" if arr.size > 64 else None)
            f.attrs["content_sha256"] = _content_digest(f)
            f.attrs["complete"] = True
            f.flush()

    _atomic_write(path, writer)
    err = error_path(out, case.key)
    if err.exists():
        err.unlink()
    return path


def write_error(out: str | Path, case: Case, error: Mapping[str, Any]) -> Path:
    """Record a failing case as ``cases/<key>.error.json`` (atomically)."""
    path = error_path(out, case.key)
    path.parent.mkdir(parents=True, exist_ok=True)
    record = {
        "study": case.study,
        "key": case.key,
        "label": case.label,
        "version": case.version,
        "inputs": _plain(case.inputs),
        **{k: error[k] for k in ("error_type", "message", "traceback") if k in error},
    }

    def writer(tmp: Path) -> None:
        tmp.write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")

    _atomic_write(path, writer)
    return path


def read_result(out: str | Path, key: str) -> dict[str, Any]:
    """Outputs of a done case: numbers as Python scalars, arrays as numpy, strings as str."""
    with h5py.File(result_path(out, key), "r") as f:
        g = f["outputs"]
        res: dict[str, Any] = {}
        for name, ds in g.items():
            v = ds[()]
            res[name] = v.item() if np.ndim(v) == 0 else np.asarray(v)
        for name, v in g.attrs.items():
            res[name] = None if v == "null" else str(v)
        return res


def read_meta(out: str | Path, key: str) -> dict[str, Any]:
    """Attributes of a case file (label, version, wall time, worker memory, ...)."""
    with h5py.File(result_path(out, key), "r") as f:
        return {k: (v.item() if hasattr(v, "item") else v) for k, v in f.attrs.items()}


# ------------------------------------------------------------------------------ running
def execute_case(func: CaseFunction, inputs: dict[str, Any]) -> dict[str, Any]:
    """Run one case (inside a worker): outputs or the error, never an exception."""
    t0 = time.perf_counter()
    try:
        outputs = dict(func(inputs))
        status: dict[str, Any] = {"status": "ok", "outputs": outputs}
    except Exception as exc:  # a failing case is a result, not a crash of the study
        status = {
            "status": "error",
            "error_type": type(exc).__name__,
            "message": str(exc),
            "traceback": traceback.format_exc(),
        }
    status["wall_time_s"] = time.perf_counter() - t0
    status["worker_pid"] = os.getpid()
    try:
        import psutil

        status["worker_rss_bytes"] = int(psutil.Process().memory_info().rss)
    except Exception:  # pragma: no cover - psutil comes with distributed
        pass
    return status


def _store(out: Path, case: Case, res: Mapping[str, Any], run: StudyRun) -> None:
    meta = {k: res[k] for k in ("wall_time_s", "worker_pid", "worker_rss_bytes") if k in res}
    if res.get("status") == "ok":
        try:
            write_result(out, case, res["outputs"], {"status": "ok", **meta})
            run.ran.append(case.key)
            return
        except Exception as exc:  # outputs that cannot be stored are a case error
            res = {
                "status": "error",
                "error_type": type(exc).__name__,
                "message": f"storing outputs failed: {exc}",
                "traceback": traceback.format_exc(),
            }
    write_error(out, case, res)
    run.ran.append(case.key)
    run.failed.append(case.key)
    if len(run.failed) <= 3:
        log.warning("case %s (%s) failed: %s", case.key, case.label, res.get("message"))
    elif len(run.failed) == 4:
        log.warning("more cases failed: see %s/*.error.json", case_dir(out))


def default_workers() -> int:
    """One worker per core."""
    return max(1, os.cpu_count() or 1)


def _prepend_sys_path(path: str) -> None:
    import sys

    if path not in sys.path:
        sys.path.insert(0, path)


class DaskPool:
    """A dask.distributed client: an existing scheduler, or a loopback-only LocalCluster."""

    def __init__(
        self,
        n_workers: int | None = None,
        scheduler: str | None = None,
        memory_limit: str | float = "3GiB",
    ):
        from distributed import Client, LocalCluster

        self.cluster = None
        if scheduler:
            self.client = Client(scheduler)
        else:
            self.cluster = LocalCluster(
                n_workers=n_workers or default_workers(),
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0",  # loopback only, any free port
                memory_limit=memory_limit,
                silence_logs=40,
            )
            self.client = Client(self.cluster)
            # local workers import the same code as this process: put the project root first
            # (an editable install made before a package had its __init__.py maps it as a
            # namespace package, which breaks importlib.resources in the workers)
            root = str(Path(__file__).resolve().parents[2])
            self.client.run(_prepend_sys_path, root)

    def __enter__(self) -> DaskPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def run_study(
    study: str,
    cases: Sequence[Case],
    func: CaseFunction,
    out: str | Path,
    n_workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    pool: DaskPool | None = None,
    memory_limit: str | float = "3GiB",
) -> StudyRun:
    """Run every case of ``cases`` that is not done yet; store each result as it arrives.

    ``n_workers=0`` runs the cases one after the other in this process (no Dask; for debugging).
    ``scheduler`` is the address of an existing Dask scheduler (results travel back to this
    process, which writes the files; the workers need the project importable and, for coupled
    cases, the system file at the same path). ``memory_limit`` per local worker ("3GiB"; a
    worker above 95 % of it is restarted by Dask and its case recorded as failed; 0: no limit).
    """
    from tqdm import tqdm

    out = Path(out)
    case_dir(out).mkdir(parents=True, exist_ok=True)
    for stale in case_dir(out).glob(".*.tmp-*"):  # left by a run killed while writing
        stale.unlink(missing_ok=True)
    keys = [c.key for c in cases]
    if len(set(keys)) != len(keys):
        raise HexsimInputError(f"study {study}", "two cases have the same inputs")
    run = StudyRun(study=study, out=out, n_cases=len(cases))
    todo = []
    for c in cases:
        if is_done(out, c.key):
            run.skipped.append(c.key)
        else:
            todo.append(c)
    t0 = time.perf_counter()
    bar = tqdm(
        total=len(cases), initial=len(run.skipped), desc=study, unit="case", disable=not progress
    )
    try:
        if not todo:
            pass
        elif n_workers == 0 and not scheduler and pool is None:
            for c in todo:
                _store(out, c, execute_case(func, c.inputs), run)
                bar.update()
        else:
            from distributed import as_completed

            own = pool is None
            pool = pool or DaskPool(
                n_workers=n_workers, scheduler=scheduler, memory_limit=memory_limit
            )
            try:
                futures = {
                    pool.client.submit(
                        execute_case, func, c.inputs, key=f"{study}-{c.key}", pure=False
                    ): c
                    for c in todo
                }
                for fut in as_completed(futures):
                    c = futures[fut]
                    try:
                        res = fut.result()
                    except Exception as exc:  # worker died (memory, segfault) or was lost
                        res = {
                            "status": "error",
                            "error_type": type(exc).__name__,
                            "message": f"task lost: {exc}",
                            "traceback": traceback.format_exc(),
                        }
                    _store(out, c, res, run)
                    bar.update()
            finally:
                if own:
                    pool.close()
    finally:
        bar.close()
    run.wall_time_s = time.perf_counter() - t0
    log.info(
        "%s: %d cases, %d already done, %d run (%d failed) in %.1f s",
        study,
        run.n_cases,
        len(run.skipped),
        len(run.ran),
        len(run.failed),
        run.wall_time_s,
    )
    return run


# ------------------------------------------------------------------------------ aggregating
def _flatten(prefix: str, value: Any, row: dict[str, Any]) -> None:
    if isinstance(value, Mapping):
        for k in sorted(value):
            _flatten(f"{prefix}.{k}" if prefix else k, value[k], row)
    elif isinstance(value, (list, tuple, np.ndarray)):
        arr = np.asarray(value)
        if arr.ndim == 1 and arr.size <= MAX_EXPANDED and arr.dtype.kind in "biuf":
            for i, v in enumerate(arr.tolist()):
                row[f"{prefix}_{i + 1}"] = v
        elif arr.ndim == 1 and arr.size <= MAX_EXPANDED:
            row[prefix] = json.dumps(_plain(value))
    else:
        row[prefix] = value


def case_rows(
    out: str | Path, cases: Iterable[Case], timing: list[dict[str, Any]] | None = None
) -> list[dict[str, Any]]:
    """One flat row per case (inputs as ``in.<path>``, then outputs), sorted by case key.

    The :data:`TIMING_OUTPUTS` go to ``timing`` (a row per done case) when given, never to the
    rows."""
    rows = []
    for c in sorted(cases, key=lambda c: c.key):
        row: dict[str, Any] = {"key": c.key, "label": c.label}
        _flatten("in", c.inputs, row)
        if is_done(out, c.key):
            row["status"] = "ok"
            row["error"] = ""
            outputs = read_result(out, c.key)
            times = {k: outputs.pop(k) for k in TIMING_OUTPUTS if k in outputs}
            if timing is not None and times:
                timing.append({"key": c.key, "label": c.label, **dict(sorted(times.items()))})
            for name in sorted(outputs):
                _flatten(name, outputs[name], row)
        elif error_path(out, c.key).exists():
            rec = json.loads(error_path(out, c.key).read_text())
            row["status"] = "error"
            row["error"] = f"{rec.get('error_type', '')}: {rec.get('message', '')}"
        else:
            row["status"] = "missing"
            row["error"] = ""
        rows.append(row)
    return rows


def aggregate(study: str, cases: Sequence[Case], out: str | Path):
    """Write ``<out>/<study>.csv`` (and ``.parquet`` when pyarrow is there); return the table.

    The table holds what the cases computed, so a resumed study's is byte-identical to an
    uninterrupted one's; how long each case took goes to ``<out>/<study>-timing.csv``."""
    import pandas as pd

    out = Path(out)
    timing: list[dict[str, Any]] = []
    rows = case_rows(out, cases, timing)
    if timing:
        pd.DataFrame(timing).to_csv(out / f"{study}-timing.csv", index=False)
    columns: list[str] = []
    for row in rows:  # first-seen order over key-sorted rows: deterministic
        columns.extend(k for k in row if k not in columns)
    table = pd.DataFrame(rows, columns=columns)
    table.to_csv(out / f"{study}.csv", index=False)
    try:
        import pyarrow  # noqa: F401

        table.to_parquet(out / f"{study}.parquet", index=False)
    except ImportError:  # pragma: no cover
        pass
    return table


def _nan_to_none(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _nan_to_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_nan_to_none(v) for v in obj]
    if isinstance(obj, (float, np.floating)) and not math.isfinite(obj):
        return None
    return obj


def write_manifest(
    out: str | Path,
    study: str,
    settings: Mapping[str, Any],
    run: StudyRun,
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """``<out>/study.json``: what the study was, with which settings, and what came out."""
    path = Path(out) / "study.json"
    record = {
        "study": study,
        "version": software_version(),
        "settings": _plain(settings),
        "n_cases": run.n_cases,
        "n_ok": run.n_ok,
        "n_failed": len(run.failed),
        "n_skipped_this_run": len(run.skipped),
        "n_run_this_run": len(run.ran),
        "wall_time_s_this_run": round(run.wall_time_s, 3),
        "table_csv": f"{study}.csv",
        **(_plain(_nan_to_none(dict(extra))) if extra else {}),
    }
    _atomic_write(path, lambda tmp: tmp.write_text(json.dumps(record, indent=2) + "\n"))
    return path
