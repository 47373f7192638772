"""The hardware-in-the-loop link over UDP: the datagrams, both ends.

:mod:`~scenarios.cosim.udp.link` (the datagrams and their MAC),
:mod:`~scenarios.cosim.udp.link_key` (the shared key),
:mod:`~scenarios.cosim.udp.link_settings` (the plant's settings and their bounds),
:mod:`~scenarios.cosim.udp.controller_handle` (an external controller as a unit of the
master), :mod:`~scenarios.cosim.udp.controller_server` (the project's PID answering the
link). May import (of :mod:`scenarios.cosim`): :mod:`~scenarios.cosim.realtime`,
:mod:`~scenarios.cosim.handles`, :mod:`~scenarios.cosim.fmi`.
"""
