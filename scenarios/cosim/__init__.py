"""The co-simulation engine: what runs connected units step by step.

Owns the system description (units, connections, supervision; TOML -> records),
the unit handles (an FMU through fmpy, or a unit class in process, behind one
interface and one error type), the fixed-step master (Gauss-Seidel / Jacobi,
supervision, verdict) with its two compiled paths (built-in units in one compiled loop,
FMUs exchanged by one C call per step), the recorder of the time series, the real-time
pacing, the UDP link to an external controller, and the system in other engines
(SSP package, libcosim, fmpy.ssp).

May import: :mod:`fmus` and the physics packages; nothing else of :mod:`scenarios`.
"""
