"""Quasi-static catenary mooring: MoorPy line system, 6-DOF look-up table, FMU."""
