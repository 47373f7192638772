"""Everything above the units: scenario files and the layers that run and study them.

The TOML files here are data: ``fig10_loaded.toml`` (the default scenario),
``fig9_unloaded.toml`` and ``systems/conventional_msds.toml`` (the units and their
connections). The code is in one sub-package per role, each importing only those
listed before it (a test in ``tests/test_layering.py`` enforces it):

- :mod:`scenarios.cosim`: the co-simulation engine (system description, unit handles,
  master, recorder);
- :mod:`scenarios.analysis`: the analysis of one recorded run (steady state, harmonics,
  figures);
- :mod:`scenarios.runs`: one scenario end to end (scenario file, unit set-up, results
  folder);
- :mod:`scenarios.sweeps`: the resumable, parallel sweep engine;
- :mod:`scenarios.studies`: the paper's studies, the physics report, reference runs;
- :mod:`scenarios.cli`: the ``msds`` command.

Below all of them: :mod:`fmus` (the units) and the physics packages; none of those
imports :mod:`scenarios`.
"""
