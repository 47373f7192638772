"""The co-simulation engine: what runs connected units step by step.

Sub-packages by role, lowest first (each imports only those before it,
``tests/test_layering.py``):

* :mod:`~scenarios.cosim.realtime` -- pacing the macro steps to the wall clock, latency
  percentiles;
* :mod:`~scenarios.cosim.handles` -- the unit interface the master drives (one error
  type) and a unit class run in process;
* :mod:`~scenarios.cosim.fmi` -- an FMU through fmpy, and the exchange of a macro step
  over FMUs in one C call;
* :mod:`~scenarios.cosim.udp` -- the hardware-in-the-loop link: its datagrams, an
  external controller as a unit, and the project's PID serving the link;
* :mod:`~scenarios.cosim.system` -- the system description (units, connections,
  supervision; TOML -> records) and its connection checks;
* :mod:`~scenarios.cosim.master` -- the in-process fixed-step master (Gauss-Seidel /
  Jacobi, supervision, verdict), its compiled native loop, the recorder;
* :mod:`~scenarios.cosim.ssp` -- the system in other engines (SSP package, libcosim,
  fmpy.ssp).

May import: :mod:`fmus` and the physics packages; nothing else of :mod:`scenarios`.
"""
