"""The sweep engine: many scenario points, in parallel, resumable, on processes or Dask.

Owns the point spec, the engine (independent points, adaptive chains, bisection,
result tables), the executors (local processes, in process, a Dask cluster, the point
store) and the task that runs one scenario point.

May import: :mod:`scenarios.runs`, :mod:`scenarios.analysis`, :mod:`scenarios.cosim`,
:mod:`fmus` and the physics packages.
"""
