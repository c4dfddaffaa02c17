"""The platform with three hinged flaps: design, meshes, mass, hydrostatics, BEM, dynamics, FMU."""
