"""NREL 5 MW turbine with its controller: BEMT tables, controller, wind, loads, FMU."""
