"""The co-simulation engine: what runs connected units step by step.

Owns the system description (units, connections, supervision; TOML -> records),
the unit handles (an FMU through fmpy, or a unit class in process, behind one
interface and one error type), the fixed-step master (Gauss-Seidel / Jacobi,
supervision, verdict) and the recorder of the time series.

May import: :mod:`fmus` and the physics packages; nothing else of :mod:`scenarios`.
"""
