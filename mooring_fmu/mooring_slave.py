"""pythonfmu slave script of the table mooring FMU; the slave is
:class:`mooring_fmu.table_mooring.HexsimMooring`.

pythonfmu 0.7 runs this script again on every ``fmi2Instantiate`` (its ``findClass``: this
module's dict as globals, fresh locals), keeps every class the script defines alive (it never
releases the class's ``__mro__`` list) and releases one reference to this module's dict that it
never took. A script defining the slave class itself therefore leaked that class with all its
methods and code on every instance (19.5 KiB per instantiate/free cycle, tracemalloc). This one
only imports the class, and takes the one reference to its dict that pythonfmu gives back (a
bare reference count, not a container: nothing can later release it twice).
"""

import ctypes

from mooring_fmu.table_mooring import HexsimMooring  # noqa: F401

ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))
