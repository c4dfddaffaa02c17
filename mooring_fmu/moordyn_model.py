"""Dynamic mooring with MoorDyn (v2, lumped-mass lines): the same line system as the MoorPy model.

:func:`write_moordyn_input` writes a MoorDyn v2 input file for a :class:`LineSystemSpec` (a
coupled 6-DOF body carrying the fairleads, fixed anchors, one line type, seabed contact with
friction). :class:`MoorDynMooring` drives it with the platform pose and velocity and returns the
load on the platform — global frame, about the platform reference point at its current position —
and the fairlead tensions.

Angles: our pose uses R = Rz(yaw)·Ry(pitch)·Rx(roll). MoorDyn's coupled-body angles are converted
to and from that convention in :func:`to_moordyn_angles` (checked in the tests by comparing the
fairlead positions MoorDyn reports with ours).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hexsim_common.errors import HexsimInputError, check_finite_array, check_positive
from hexsim_common.frames import rotation_matrix
from mooring_fmu.lines import LineSystemSpec

# MoorDyn default hydrodynamic coefficients of studless chain (OC4 MoorDyn model values)
CHAIN_CD, CHAIN_CA, CHAIN_CDAX, CHAIN_CAAX = 1.2, 1.0, 0.4, 0.0


def to_moordyn_angles(roll: float, pitch: float, yaw: float) -> list[float]:
    """MoorDyn body angles giving our rotation R = Rz(yaw) Ry(pitch) Rx(roll).

    MoorDyn v2 builds a coupled body's orientation from its three angles as an intrinsic
    x-y-z sequence, R = Rx(a) Ry(b) Rz(c); solve it for (a, b, c) from R.
    """
    R = rotation_matrix(roll, pitch, yaw)
    b = float(np.arcsin(np.clip(R[0, 2], -1.0, 1.0)))
    a = float(np.arctan2(-R[1, 2], R[2, 2]))
    c = float(np.arctan2(-R[0, 1], R[0, 0]))
    return [a, b, c]


def write_moordyn_input(
    spec: LineSystemSpec,
    path: str | Path,
    n_segments: int = 20,
    dt: float = 5e-4,
    seabed_stiffness: float = 3.0e6,
    seabed_damping: float = 3.0e5,
    t_max_ic: float = 120.0,
) -> Path:
    """Write the MoorDyn v2 input file of ``spec`` to ``path``."""
    check_positive("dt", dt)
    if int(n_segments) < 2:
        raise HexsimInputError("n_segments", f"must be >= 2, got {n_segments}")
    d, m, ea = spec.scaled_diameter, spec.scaled_mass_per_length, spec.scaled_axial_stiffness
    lines = [
        "MoorDyn v2 input file written by hexsim (mooring_fmu.moordyn_model)",
        f"{spec.name}, diameter scale {spec.diameter_scale:.6f}",
        "---------------------- LINE TYPES -----------------------------------",
        "TypeName  Diam  Mass/m  EA  BA/-zeta  EI  Cd  Ca  CdAx  CaAx",
        "(name)  (m)  (kg/m)  (N)  (N-s/-)  (N-m^2)  (-)  (-)  (-)  (-)",
        f"chain  {d:.6g}  {m:.6g}  {ea:.6g}  -1.0  0.0  {CHAIN_CD}  {CHAIN_CA}  "
        f"{CHAIN_CDAX}  {CHAIN_CAAX}",
        "----------------------- BODIES ---------------------------------------",
        "ID  Attachment  X0  Y0  Z0  r0  p0  y0  Mass  CG*  I*  Volume  CdA*  Ca*",
        "(#)  (-)  (m)  (m)  (m)  (deg)  (deg)  (deg)  (kg)  (m)  (kg-m^2)  (m^3)  (m^2)  (-)",
        "1  coupled  0  0  0  0  0  0  0  0  0  0  0  0",
        "---------------------- POINTS ---------------------------------------",
        "ID  Attachment  X  Y  Z  Mass  Volume  CdA  Ca",
        "(#)  (-)  (m)  (m)  (m)  (kg)  (m^3)  (m^2)  (-)",
    ]
    n = 0
    for anchor, fair in zip(spec.anchors(), spec.fairleads(), strict=True):
        lines.append(f"{n + 1}  Fixed  {anchor[0]:.6f}  {anchor[1]:.6f}  {anchor[2]:.6f}  0 0 0 0")
        lines.append(f"{n + 2}  Body1  {fair[0]:.6f}  {fair[1]:.6f}  {fair[2]:.6f}  0 0 0 0")
        n += 2
    lines += [
        "---------------------- LINES ----------------------------------------",
        "ID  LineType  AttachA  AttachB  UnstrLen  NumSegs  LineOutputs",
        "(#)  (name)  (#)  (#)  (m)  (-)  (-)",
    ]
    for i in range(n // 2):
        lines.append(f"{i + 1}  chain  {2 * i + 1}  {2 * i + 2}  {spec.length}  {n_segments}  -")
    lines += [
        "---------------------- OPTIONS --------------------------------------",
        f"{dt}  dtM",
        f"{seabed_stiffness}  kbot",
        f"{seabed_damping}  cbot",
        f"{t_max_ic}  TmaxIC",
        "9.81  g",
        f"{spec.water_depth}  WtrDpth",
        "1025  rho",
        f"{spec.seabed_friction}  FrictionCoefficient",
        "0  WriteLog",
        "1  disableOutTime",
        "1  disableOutput",
        "----------------------- OUTPUTS -------------------------------------",
        "------------------------- need this line ----------------------------",
    ]
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


class MoorDynMooring:
    """A running MoorDyn system driven by the platform pose and velocity."""

    def __init__(
        self,
        spec: LineSystemSpec | None = None,
        input_file: str | Path | None = None,
        pose: ArrayLike = (0, 0, 0, 0, 0, 0),
        velocity: ArrayLike = (0, 0, 0, 0, 0, 0),
        **options,
    ):
        import moordyn

        self._md = moordyn
        self._tmp = None
        if input_file is None:
            if spec is None:
                raise HexsimInputError("spec", "give a LineSystemSpec or a MoorDyn input file")
            self._tmp = tempfile.TemporaryDirectory(prefix="hexsim_moordyn_")
            input_file = write_moordyn_input(spec, Path(self._tmp.name) / "lines.txt", **options)
        input_file = Path(input_file)
        if not input_file.is_file():
            raise HexsimInputError("moordyn_file", f"no such file: {input_file}")
        self.system = moordyn.Create(str(input_file))
        if self.system is None:
            raise HexsimInputError("moordyn_file", f"MoorDyn cannot read {input_file}")
        moordyn.SetVerbosity(self.system, moordyn.LEVEL_NONE)
        if moordyn.NCoupledDOF(self.system) != 6:
            raise HexsimInputError(
                "moordyn_file", "needs exactly one coupled 6-DOF body and no other coupled object"
            )
        x, v = self._state(pose, velocity)
        err = moordyn.Init(self.system, x, v)
        if err != moordyn.ERRCODE_SUCCESS:
            raise RuntimeError(f"MoorDyn initialisation failed (error code {err})")
        self.n_lines = moordyn.GetNumberLines(self.system)
        self._lines = [moordyn.GetLine(self.system, i + 1) for i in range(self.n_lines)]
        self.loads = np.zeros(6)

    @staticmethod
    def _state(pose: ArrayLike, velocity: ArrayLike) -> tuple[list[float], list[float]]:
        pose = np.asarray(pose, dtype=float)
        vel = np.asarray(velocity, dtype=float)
        check_finite_array("pose", pose)
        check_finite_array("velocity", vel)
        return [*pose[:3].tolist(), *to_moordyn_angles(*pose[3:])], vel.tolist()

    def step(self, pose: ArrayLike, velocity: ArrayLike, t: float, dt: float) -> NDArray:
        """Advance t -> t + dt with the platform moving at ``velocity`` from ``pose``."""
        x, v = self._state(pose, velocity)
        f = self._md.Step(self.system, x, v, t, dt)
        if f is None or not np.all(np.isfinite(f)):
            raise RuntimeError(f"MoorDyn step failed at t={t}")
        self.loads = np.asarray(f, dtype=float)
        return self.loads

    def body_loads(self) -> NDArray:
        """The current load of the lines on the platform (after Init or the last step)."""
        body = self._md.GetBody(self.system, 1)
        return np.asarray(self._md.GetBodyForce(body), dtype=float)

    def tensions(self) -> NDArray:
        return np.array([self._md.GetLineFairTen(line) for line in self._lines])

    def serialize(self) -> bytes:
        return self._md.Serialize(self.system)

    def deserialize(self, data: bytes) -> None:
        self._md.Deserialize(self.system, data)

    def close(self) -> None:
        if self.system is not None:
            self._md.Close(self.system)
            self.system = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None
