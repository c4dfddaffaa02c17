"""A Bladed-style DISCON controller (e.g. ROSCO's ``libdiscon.so``) called through avrSWAP.

Each instance copies the shared library to its own temporary file before loading it, so that two
turbines (or two FMU instances) in one process do not share the library's global state. The
controller's input file is copied beside it with logging off and its performance-table path made
absolute. avrSWAP indices follow the Bladed convention as read by ROSCO (``ReadAvrSWAP``): 1 status,
2 time, 3 step, 4/33/34 blade pitch, 10 pitch actuator type (0 position), 14/15 power, 20 generator
speed, 21 rotor speed, 23 generator torque, 27 hub wind, 28 collective pitch, 49-51 string sizes,
60 azimuth, 61 blades; outputs 45 pitch command, 47 generator torque demand.
"""

from __future__ import annotations

import ctypes
import math
import shutil
import tempfile
from pathlib import Path

from hexsim_common.errors import HexsimInputError
from turbine_fmu.spec import TurbineSpec

SWAP_SIZE = 3000
MSG_SIZE = 1024


def rosco_library() -> Path | None:
    """Path of ROSCO's compiled controller if the ``rosco`` package is installed."""
    try:
        import rosco
    except ImportError:
        return None
    p = Path(rosco.__file__).parent / "lib" / "libdiscon.so"
    return p if p.is_file() else None


def _prepare_infile(infile: Path, folder: Path) -> Path:
    """Copy DISCON.IN with logging off, the standard interface, and absolute file paths."""
    lines = infile.read_text(errors="replace").splitlines()
    out = []
    for ln in lines:
        key = ln.split("!", 1)[1].split()[0] if "!" in ln and ln.split("!", 1)[1].split() else ""
        value = ln.split("!", 1)[0].strip()
        if key == "LoggingLevel":
            ln = "0    ! LoggingLevel"
        elif key == "Ext_Interface":
            ln = "0    ! Ext_Interface"
        elif key in ("PerfFileName", "OL_Filename") and value.startswith('"'):
            name = value.strip('"')
            if name and name.lower() != "unused" and not Path(name).is_absolute():
                ln = f'"{(infile.parent / name).resolve()}"    ! {key}'
        out.append(ln)
    dst = folder / "DISCON.IN"
    dst.write_text("\n".join(out) + "\n")
    return dst


def discon_with_builtin_gains(
    infile: str | Path, out: str | Path, tuning=None, tables=None, spec: TurbineSpec | None = None,
) -> Path:
    """Write a copy of ROSCO's ``infile`` (DISCON.IN) whose pitch gain schedule (``PC_GS_KP``,
    ``PC_GS_KI`` at its own ``PC_GS_angles``) is the built-in controller's for ``tuning``
    (ControllerParams, default: the floating default), in ROSCO's sign convention (error =
    reference - speed, so both gains negative); the performance-table path made absolute."""
    import numpy as np

    from turbine_fmu.controller import ControllerParams, tune
    from turbine_fmu.tables import RotorTables

    infile, out = Path(infile), Path(out)
    t = tune(tables or RotorTables.from_file(), spec or TurbineSpec(), tuning or ControllerParams())
    lines = infile.read_text(errors="replace").splitlines()
    keys = [ln.split("!", 1)[1].split()[0] if "!" in ln and ln.split("!", 1)[1].split() else ""
            for ln in lines]  # fmt: skip
    if "PC_GS_angles" not in keys:
        raise HexsimInputError("discon_infile", f"{infile}: no PC_GS_angles line")
    angles = np.array([float(v) for v in lines[keys.index("PC_GS_angles")].split("!")[0].split()])
    gains = {"PC_GS_KP": -np.interp(angles, t.pitch_sched, t.kp_sched),
             "PC_GS_KI": -np.interp(angles, t.pitch_sched, t.ki_sched)}  # fmt: skip
    for i, key in enumerate(keys):
        if key in gains:
            lines[i] = "   ".join(f"{g:.5e}" for g in gains[key]) + f"   ! {key} - hexsim built-in"
        name = lines[i].split("!", 1)[0].strip().strip('"')
        if key == "PerfFileName" and name and not Path(name).is_absolute():
            lines[i] = f'"{(infile.parent / name).resolve()}"    ! {key}'
    out.write_text("\n".join(lines) + "\n")
    return out


class DisconController:
    """Calls ``DISCON(avrSWAP, aviFAIL, accINFILE, avcOUTNAME, avcMSG)`` every step."""

    def __init__(self, library: str | Path, infile: str | Path, spec: TurbineSpec):
        library, infile = Path(library), Path(infile)
        if not library.is_file():
            raise HexsimInputError("discon_library", f"file not found: {library}")
        if not infile.is_file():
            raise HexsimInputError("discon_infile", f"file not found: {infile}")
        self.spec = spec
        self._started = False
        self._dir = Path(tempfile.mkdtemp(prefix="hexsim_discon_"))
        try:
            self._load(library, infile)
        except BaseException:  # a failed load leaves no folder behind
            shutil.rmtree(self._dir, ignore_errors=True)
            raise

    def _load(self, library: Path, infile: Path) -> None:
        # keep the library's layout two folders deep, with its wheel's vendored dependencies
        # (auditwheel's ``$ORIGIN/../../<dist>.libs`` RPATH) linked beside, so the copy loads
        nest = self._dir / "pkg" / "lib"
        nest.mkdir(parents=True)
        for libs in library.resolve().parent.parent.parent.glob("*.libs"):
            (self._dir / libs.name).symlink_to(libs, target_is_directory=True)
        copy = nest / f"discon_{id(self):x}{library.suffix}"
        shutil.copy2(library, copy)
        try:
            self._lib = ctypes.CDLL(str(copy), mode=ctypes.RTLD_LOCAL)
            self._fn = self._lib.DISCON
        except (OSError, AttributeError) as exc:
            raise HexsimInputError("discon_library", f"cannot load DISCON from it: {exc}") from None
        self._fn.restype = None
        self._fn.argtypes = [
            ctypes.POINTER(ctypes.c_float),
            ctypes.POINTER(ctypes.c_int),
            ctypes.c_char_p,
            ctypes.c_char_p,
            ctypes.c_char_p,
        ]
        self._infile = str(_prepare_infile(infile, self._dir)).encode() + b"\0"
        self._outname = str(self._dir / "hexsim").encode() + b"\0"
        self._msg = ctypes.create_string_buffer(MSG_SIZE)
        self._fail = ctypes.c_int(0)
        self.swap = (ctypes.c_float * SWAP_SIZE)()
        self._started = False
        self.pitch = 0.0
        self.torque = 0.0

    def _call(self, status: int) -> None:
        s = self.swap
        s[0] = status
        s[48] = MSG_SIZE
        s[49] = len(self._infile)
        s[50] = len(self._outname)
        s[9] = 0  # pitch position actuator
        s[27] = 0  # collective pitch
        s[60] = 3
        s[128] = SWAP_SIZE
        self._fail.value = 0
        self._fn(s, ctypes.byref(self._fail), self._infile, self._outname, self._msg)
        if self._fail.value < 0:
            msg = self._msg.value.decode(errors="replace").strip()
            raise HexsimInputError("discon_library", f"controller failed: {msg}")

    def _measure(self, t, h, gen_speed, pitch, torque, wind_hub, azimuth=0.0) -> None:
        s = self.swap
        eta = self.spec.generator_efficiency
        s[1], s[2] = t, h
        s[3] = s[32] = s[33] = pitch
        s[13] = torque * gen_speed
        s[14] = eta * torque * gen_speed
        s[19] = gen_speed
        s[20] = gen_speed / self.spec.gearbox_ratio
        s[22] = torque
        s[26] = wind_hub
        s[59] = azimuth

    def reset(self, wind: float, rotor_speed: float, pitch: float, torque: float) -> None:
        """First call (status 0): the controller reads its input file and initialises."""
        self._measure(0.0, 0.02, rotor_speed * self.spec.gearbox_ratio, pitch, torque, wind)
        self.swap[2] = 0.02
        self._call(0)
        self._started = True
        self.pitch, self.torque = pitch, torque

    def step(self, t, h, gen_speed, wind_eff, pitch_rate, pitch, torque, wind_hub):
        """One controller call at time t + h; returns (generator torque, collective pitch)."""
        self._measure(t + h, h, gen_speed, pitch, torque, wind_hub)
        self._call(1)
        tq, b = float(self.swap[46]), float(self.swap[44])
        if not (math.isfinite(tq) and math.isfinite(b)):
            raise HexsimInputError("discon_library", f"non-finite demand: torque {tq}, pitch {b}")
        self.torque, self.pitch = tq, b
        return tq, b

    def close(self) -> None:
        if self._started:
            try:
                self._call(-1)
            except HexsimInputError:
                pass
            self._started = False
        shutil.rmtree(self._dir, ignore_errors=True)

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - best effort at interpreter exit
            pass
