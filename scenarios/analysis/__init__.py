"""The analysis of one recorded run: steady state, harmonics, spectra and the run's figures.

Owns the harmonic fit of m f_o +- n f_i, the steady-state judgement, the run summary
analysis and the per-run figures (with the shared figure canvas).

May import: :mod:`scenarios.cosim` (the recorded :class:`TimeSeries`), :mod:`fmus`
and the physics packages.
"""
