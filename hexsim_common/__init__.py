"""Common ground shared by every hexsim package: constants, frames, errors, logging, HDF5 buffers.

Kept free of heavy imports so that each FMU can vendor it (see ``orchestrator.fmu_build``).
"""
