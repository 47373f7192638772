"""The in-process fixed-step master: Gauss-Seidel / Jacobi, supervision, verdict, record.

:mod:`~scenarios.cosim.master.co_simulation` (the master), its records, the recorder,
the supervision kernel (one definition for both loops), the operation-signal kernel and
the compiled native loop. May import (of :mod:`scenarios.cosim`): every sub-package but
:mod:`~scenarios.cosim.ssp`.
"""
