"""The system a master runs: units, connections, supervision (TOML -> records), checked.

May import (of :mod:`scenarios.cosim`): the sub-packages below it,
:mod:`~scenarios.cosim.realtime` ... :mod:`~scenarios.cosim.udp`.
"""
