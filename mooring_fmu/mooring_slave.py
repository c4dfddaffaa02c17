"""FMU slave script of the table mooring FMU; the slave is
:class:`mooring_fmu.table_mooring.HexsimMooring` (the runtime, ``fmi_runtime``, imports this module
once and instantiates the Fmi2Slave class it finds here).
"""

from mooring_fmu.table_mooring import HexsimMooring  # noqa: F401
