"""The mooring FMUs' side of the interface contract: the variables every mooring FMU declares."""

from __future__ import annotations

from hexsim_common.fmi_slave import HexsimSlave

POSE = ("x", "y", "z", "roll", "pitch", "yaw")
VEL = ("vx", "vy", "vz", "wx", "wy", "wz")
LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")


def declare_mooring_io(slave: HexsimSlave) -> None:
    """Declare pose and velocity inputs, load and fairlead-tension outputs (docs/interfaces.md)."""
    for name, unit in zip(POSE, ("m",) * 3 + ("rad",) * 3, strict=True):
        slave.declare(name, "input", 0.0, unit, f"platform pose: {name}")
    for name, unit in zip(VEL, ("m/s",) * 3 + ("rad/s",) * 3, strict=True):
        slave.declare(name, "input", 0.0, unit, f"platform velocity (global): {name}")
    for name, unit in zip(LOADS, ("N",) * 3 + ("N.m",) * 3, strict=True):
        slave.declare(name, "output", 0.0, unit, f"mooring load on the platform: {name}")
    for i in range(1, 4):
        slave.declare(f"tension{i}", "output", 0.0, "N", f"fairlead tension of line {i}")
