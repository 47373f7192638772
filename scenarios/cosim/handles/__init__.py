"""The units as the master sees them: one interface, one error type, a unit in process.

May import (of :mod:`scenarios.cosim`): :mod:`~scenarios.cosim.realtime`.
"""
