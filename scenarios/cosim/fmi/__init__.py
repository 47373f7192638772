"""FMI 2.0 co-simulation FMUs as units: one through fmpy, a macro step over all in C.

May import (of :mod:`scenarios.cosim`): :mod:`~scenarios.cosim.realtime`,
:mod:`~scenarios.cosim.handles`.
"""
