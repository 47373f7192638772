"""The paper's studies and the reports built on runs and sweeps.

Owns ``msds paper`` (every figure's sweep, the results, the figures, the claims
report), the closed-loop Campbell diagram, the run-up waterfall, the physics-core
report and the monolithic (tightly coupled) reference run.

May import: :mod:`scenarios.sweeps`, :mod:`scenarios.runs`, :mod:`scenarios.analysis`,
:mod:`scenarios.cosim`, :mod:`fmus` and the physics packages.
"""
