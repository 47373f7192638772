"""The system in other engines: the SSP 1.0 package, libcosim, fmpy.ssp.

May import (of :mod:`scenarios.cosim`): every other sub-package.
"""
