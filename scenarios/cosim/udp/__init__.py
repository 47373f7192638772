"""The hardware-in-the-loop link over UDP: the datagrams, both ends.

:mod:`~scenarios.cosim.udp.link` (the datagrams),
:mod:`~scenarios.cosim.udp.controller_handle` (an external controller as a unit of the
master), :mod:`~scenarios.cosim.udp.controller_server` (the project's PID answering the
link). May import (of :mod:`scenarios.cosim`): :mod:`~scenarios.cosim.realtime`,
:mod:`~scenarios.cosim.handles`, :mod:`~scenarios.cosim.fmi`.
"""
