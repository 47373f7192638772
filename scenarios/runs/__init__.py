"""One scenario end to end: read the scenario file, open the units, run, write the folder.

Owns the scenario file (TOML -> :class:`Scenario`), the set-up of the units from the
model, the scenario and the system description (roles, parameters, signals), the run
of each AMB model with its results folder, the progress bar, and the controller
server behind the UDP link.

May import: :mod:`scenarios.cosim`, :mod:`scenarios.analysis`, :mod:`fmus` and the
physics packages.
"""
