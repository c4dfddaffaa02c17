"""Checkpoints of a running system, stored in its result file, to resume or branch a run.

A checkpoint is everything the coupling loop carries from one communication step to the next:
each FMU's ``fmi2SerializeFMUstate`` bytes, the master's time, steps done and signal vectors
(:meth:`Master.master_state`: every output last read, which the next step's inputs come from) and
the result file's row count at that moment. Layout in the result file::

    /checkpoints            attrs: latest (n of the newest complete checkpoint)
    /checkpoints/<n>        attrs: time, steps_done, n_rows, master (JSON), complete (written last)
    /checkpoints/<n>/<fmu>  uint8: the FMU's serialised state (opaque)

Only the newest ``keep`` complete checkpoints are kept (the older one is deleted after the new one
is flushed, so a kill while writing leaves the previous one usable).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from hexsim_common.errors import HexsimInputError, HexsimInputErrors

GROUP = "checkpoints"


@dataclass
class Checkpoint:
    """One saved state of a run."""

    time: float
    steps_done: int
    n_rows: int
    master: dict[str, Any]
    fmu_states: dict[str, bytes]
    number: int = 0


def check_serializable(master) -> None:
    """Refuse, naming them, FMUs that do not declare canGetAndSetFMUstate and
    canSerializeFMUstate."""
    bad = [i for i in master.instances if not i.can_serialize()]
    if bad:
        raise HexsimInputErrors(
            [HexsimInputError(f"FMU '{i.name}' ({i.path.name})",
                              "does not declare canGetAndSetFMUstate and canSerializeFMUstate: "
                              "its state cannot be saved, so the run cannot be checkpointed")
             for i in bad],  # fmt: skip
            context="checkpoint",
        )


def capture(master, n_rows: int) -> Checkpoint:
    """The master's and every FMU's state now (``n_rows``: rows written to the result file)."""
    t = float(master.end_time)
    return Checkpoint(
        time=t,
        steps_done=int(master.steps_done),
        n_rows=int(n_rows),
        master=master.master_state(),
        fmu_states={i.name: i.serialized_state(t) for i in master.instances},
    )


def restore(master, ckpt: Checkpoint) -> None:
    """Set every FMU's saved state and the master's (after the master's initialisation)."""
    for inst in master.instances:
        inst.restore_state(ckpt.time, ckpt.fmu_states[inst.name])
    master.set_master_state(ckpt.master)


def write(f: h5py.File, ckpt: Checkpoint, keep: int = 2) -> int:
    """Add ``ckpt`` to the open result file ``f`` (flushed), drop all but the newest ``keep``."""
    root = f.require_group(GROUP)
    for name in list(root):  # an incomplete one left by a kill while writing
        if not root[name].attrs.get("complete", False):
            del root[name]
    numbers = _complete_numbers(root)
    n = max(numbers, default=-1) + 1
    g = root.create_group(str(n))
    for name, blob in ckpt.fmu_states.items():
        g.create_dataset(name, data=np.frombuffer(blob, dtype=np.uint8))
    g.attrs["time"] = ckpt.time
    g.attrs["steps_done"] = ckpt.steps_done
    g.attrs["n_rows"] = ckpt.n_rows
    g.attrs["master"] = json.dumps(ckpt.master)
    f.flush()
    g.attrs["complete"] = True
    root.attrs["latest"] = n
    f.flush()
    for old in sorted(numbers)[: max(0, len(numbers) + 1 - keep)]:
        del root[str(old)]
    f.flush()
    return n


def _complete_numbers(root: h5py.Group) -> list[int]:
    return [int(k) for k in root if root[k].attrs.get("complete", False)]


def read_latest(path: str | Path) -> Checkpoint:
    """The newest complete checkpoint of a result file (an error naming the file if none)."""
    with h5py.File(path, "r") as f:
        root = f.get(GROUP)
        numbers = _complete_numbers(root) if root is not None else []
        if not numbers:
            raise HexsimInputError(
                str(path), "has no checkpoint to continue from (run with --checkpoint-every)"
            )
        n = max(numbers)
        g = root[str(n)]
        return Checkpoint(
            time=float(g.attrs["time"]),
            steps_done=int(g.attrs["steps_done"]),
            n_rows=int(g.attrs["n_rows"]),
            master=json.loads(g.attrs["master"]),
            fmu_states={k: g[k][()].tobytes() for k in g},
            number=n,
        )


def checkpoint_steps(every: float | None, step: float) -> int:
    """``every`` seconds of simulated time as a whole number of communication steps (0: off)."""
    if every is None or every == 0:
        return 0
    if not (isinstance(every, int | float) and np.isfinite(every) and every > 0):
        raise HexsimInputError("--checkpoint-every", f"must be > 0 s, got {every!r}")
    n = every / step
    if n < 0.5 or abs(n - round(n)) > 1e-6 * max(1.0, n):
        raise HexsimInputError(
            "--checkpoint-every", f"must be a whole number of steps of {step} s, got {every} s"
        )
    return int(round(n))
