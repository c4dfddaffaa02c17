"""The catenary line table: the quasi-static mooring load from one 2-D table of the line.

A quasi-static catenary line's pull on its fairlead depends only on where the fairlead is with
respect to the anchor: the horizontal span and the height above the anchor (MoorPy solves
exactly this 2-D problem in ``Line.staticSolve``). Our three lines are identical (same chain,
length and water depth), so one table of the horizontal and vertical fairlead forces over
(span, height), solved with MoorPy, gives the load at any pose: place the fairleads with the
rigid-body rotation, interpolate each line's forces bilinearly, sum the forces and their moments
about the reference point (exact kinematics). The 6-D pose table of a WEC-Sim/MOST file spends
its points on this kinematics; here all points go to the catenary: the default 0.5 m table
(21 000 MoorPy line solves, ~25 s, < 1 MB) is within 0.03 % of the load range of MoorPy's full
solve at every pose of the operating envelope (``tests/mooring/test_line_table.py``).

hexsim HDF5 layout (``format = "hexsim-mooring-lines"``, ``version = 1``)::

    /span      (ns,)  uniform, increasing horizontal anchor-to-fairlead distance [m]
    /height    (nh,)  uniform, increasing fairlead height above the anchor [m]
    /hf        (ns, nh)  horizontal pull of the line on the fairlead, towards the anchor [N]
    /vf        (ns, nh)  vertical pull, downwards [N]
    /fairleads (n, 3)  fairleads in the platform frame [m]
    /anchors   (n, 3)  anchors in the global frame [m]
    /damping   (6, 6) optional linear damping, as in the 6-D table
    root attrs: description, frame, reference_point, line_system (JSON of the LineSystemSpec)
"""

from __future__ import annotations

import itertools
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from hexsim_common.errors import HexsimInputError, check_positive
from hexsim_common.frames import rotation_matrix
from hexsim_common.logs import get_logger
from mooring_fmu.lines import LineSystemSpec, MooringSystem

log = get_logger("mooring.line_table")

LINE_FORMAT = "hexsim-mooring-lines"
# poses a line table covers without clamping: the box of the former 6-D table
POSE_BOX = (40.0, 40.0, 10.0, np.radians(15.0), np.radians(15.0), np.radians(20.0))
DEFAULT_SPACING = 0.5  # [m] in span and height


def _uniform(name: str, b: NDArray) -> NDArray[np.float64]:
    b = np.asarray(b, dtype=float).ravel()
    d = np.diff(b)
    if b.size < 2 or not np.all(np.isfinite(b)) or d.min() <= 0 or np.ptp(d) > 1e-9 * d.mean():
        raise HexsimInputError(name, "needs >= 2 finite, uniformly spaced increasing values")
    return b


@dataclass
class LineTable:
    """Fairlead forces of one catenary line over (span, height), and where the lines are."""

    span: NDArray[np.float64]
    height: NDArray[np.float64]
    hf: NDArray[np.float64]
    vf: NDArray[np.float64]
    fairleads: NDArray[np.float64]
    anchors: NDArray[np.float64]
    description: str = ""
    line_system: dict = field(default_factory=dict)
    damping: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        self.span = _uniform("span", self.span)
        self.height = _uniform("height", self.height)
        shape = (self.span.size, self.height.size)
        for name in ("hf", "vf"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != shape or not np.all(np.isfinite(a)):
                raise HexsimInputError(name, f"must be finite with shape {shape}, got {a.shape}")
            setattr(self, name, a)
        self.fairleads = np.asarray(self.fairleads, dtype=float)
        self.anchors = np.asarray(self.anchors, dtype=float)
        if self.fairleads.ndim != 2 or self.fairleads.shape[1] != 3:
            raise HexsimInputError("fairleads", f"must be (n, 3), got {self.fairleads.shape}")
        if self.anchors.shape != self.fairleads.shape:
            raise HexsimInputError("anchors", f"must be {self.fairleads.shape} as the fairleads")
        if self.damping is not None:
            self.damping = np.asarray(self.damping, dtype=float)
            if self.damping.shape != (6, 6) or not np.all(np.isfinite(self.damping)):
                raise HexsimInputError("damping", "must be a finite 6x6 matrix")

    @property
    def n_lines(self) -> int:
        return len(self.fairleads)

    def scaled(self, k: float) -> LineTable:
        """The same table with all forces times ``k`` (a chain of diameter s·sqrt(k))."""
        return LineTable(self.span, self.height, self.hf * k, self.vf * k, self.fairleads,
                         self.anchors, self.description, dict(self.line_system),
                         self.damping)  # fmt: skip


def span_height_range(
    spec: LineSystemSpec, box: tuple[float, ...] = POSE_BOX, margin: float = 1.0
) -> tuple[tuple[float, float], tuple[float, float]]:
    """(span, height) ranges [m] the fairleads reach for poses in ``box`` (+- ``margin``)."""
    spans, heights = [], []
    fair, anch = spec.fairleads(), spec.anchors()
    levels = [np.linspace(-h, h, 5) for h in box[3:]]
    for roll, pitch, yaw in itertools.product(*levels):
        r = fair @ rotation_matrix(roll, pitch, yaw).T
        for sx, sy in itertools.product((-1.0, 0.0, 1.0), repeat=2):
            d = anch[:, :2] - r[:, :2] - [sx * box[0], sy * box[1]]
            spans.append(np.hypot(d[:, 0], d[:, 1]))
        heights.append(r[:, 2] - anch[:, 2] + box[2])
        heights.append(r[:, 2] - anch[:, 2] - box[2])
    s, h = np.concatenate(spans), np.concatenate(heights)
    return (s.min() - margin, s.max() + margin), (h.min() - margin, h.max() + margin)


def generate_line_table(
    spec: LineSystemSpec,
    spacing: float = DEFAULT_SPACING,
    box: tuple[float, ...] = POSE_BOX,
) -> LineTable:
    """Solve one line of ``spec`` with MoorPy over the (span, height) its fairlead reaches in
    ``box``, every ``spacing`` metres (each solve starts from its neighbour's). The lines of a
    :class:`LineSystemSpec` share chain, length and anchor depth, so one table serves all."""
    check_positive("spacing", spacing)
    (s0, s1), (h0, h1) = span_height_range(spec, box)
    anchor, fair = spec.anchors()[0], spec.fairleads()[0]
    # the rest position is a node: the pull at rest is MoorPy's, not an interpolation of it
    rest_s, rest_h = float(np.hypot(*(fair - anchor)[:2])), float(fair[2] - anchor[2])
    n0, n1 = np.ceil((rest_s - s0) / spacing), np.ceil((s1 - rest_s) / spacing)
    span = rest_s + spacing * np.arange(-n0, n1 + 1)
    n0, n1 = np.ceil((rest_h - h0) / spacing), np.ceil((h1 - rest_h) / spacing)
    height = rest_h + spacing * np.arange(-n0, n1 + 1)
    ms = MooringSystem(spec)
    line = ms.system.lineList[0]
    out = -anchor[:2] / np.hypot(*anchor[:2])  # horizontal direction anchor -> platform
    hf = np.empty((span.size, height.size))
    vf = np.empty_like(hf)
    t0 = time.perf_counter()
    for i, s in enumerate(span):
        order = range(height.size) if i % 2 == 0 else range(height.size - 1, -1, -1)
        for j in order:  # snake order: the previous solve is the neighbour
            line.setEndPosition(np.r_[anchor[:2] + s * out, anchor[2] + height[j]], 1)
            try:
                line.staticSolve()
            except Exception:  # noqa: BLE001 - MoorPy's catenary guess can fail: restart it once
                line.HF = line.VF = 0.0
                try:
                    line.staticSolve()
                except Exception as exc:
                    raise RuntimeError(
                        f"MoorPy failed at span {s:.3f} m, height {height[j]:.3f} m: {exc}"
                    ) from exc
            fb = np.asarray(line.fB, dtype=float)
            hf[i, j] = float(np.hypot(fb[0], fb[1]))
            vf[i, j] = -float(fb[2])
    dt = time.perf_counter() - t0
    log.info("line table: %d MoorPy line solves in %.1f s", hf.size, dt)
    desc = (
        f"Quasi-static MoorPy catenary of one line of '{spec.name}' (diameter scale "
        f"{spec.diameter_scale:.5f}) on a {span.size} x {height.size} grid of (span, height), "
        f"spacing {spacing} m, covering poses within +-{box[0]:g} m, +-{box[1]:g} m, "
        f"+-{box[2]:g} m, +-{np.degrees(box[3]):g} deg, +-{np.degrees(box[4]):g} deg, "
        f"+-{np.degrees(box[5]):g} deg. Generated in {dt:.0f} s."
    )
    return LineTable(span, height, hf, vf, spec.fairleads(), spec.anchors(), desc,
                     spec.describe())  # fmt: skip


def save_line_table(table: LineTable, path: str | Path) -> Path:
    """Write ``table`` in the hexsim line-table HDF5 layout (float64, gzip)."""
    import h5py

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    comp = dict(compression="gzip", compression_opts=6, shuffle=True)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = LINE_FORMAT
        f.attrs["version"] = 1
        f.attrs["description"] = table.description
        f.attrs["frame"] = "global (z up), loads on the platform"
        f.attrs["reference_point"] = "platform reference point at its current position"
        f.attrs["line_system"] = json.dumps(table.line_system)
        f.create_dataset("span", data=table.span).attrs["unit"] = "m"
        f.create_dataset("height", data=table.height).attrs["unit"] = "m"
        f.create_dataset("hf", data=table.hf, **comp).attrs["unit"] = "N"
        f.create_dataset("vf", data=table.vf, **comp).attrs["unit"] = "N"
        f.create_dataset("fairleads", data=table.fairleads).attrs["unit"] = "m, platform frame"
        f.create_dataset("anchors", data=table.anchors).attrs["unit"] = "m, global frame"
        if table.damping is not None:
            f.create_dataset("damping", data=table.damping).attrs["units"] = "SI, F = -C v"
    return path


def read_line_table(f) -> LineTable:
    """The line table in the open h5py file ``f`` (its format attribute already checked)."""
    names = ("span", "height", "hf", "vf", "fairleads", "anchors")
    return LineTable(
        *(f[n][()] for n in names),
        description=str(f.attrs.get("description", "")),
        line_system=json.loads(f.attrs.get("line_system", "{}")),
        damping=f["damping"][()] if "damping" in f else None,
    )
