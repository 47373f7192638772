"""The exchange of a macro step, defined once: the order of gather/set, step, get, check.

What Gauss-Seidel and Jacobi mean for the master is a list of operations on its units,
:func:`exchange_schedule`, which the three executors of a macro step walk without
deciding anything themselves:

* the generic master's Python loop (any :class:`~scenarios.cosim.handles.unit_handle.UnitHandle`);
* the C exchange over FMUs (:mod:`scenarios.cosim.fmi.exchange`, ``exchange.c``);
* the compiled native loop over the built-in units' kernels
  (:func:`scenarios.cosim.master.native_loop.run_block`).

Why data and not one executable function: the three media cannot share one. The FMU
path must call the FMUs' C functions without Python in between; the native loop must
call the units' numba kernels inlined, with no function pointer in the way; the generic
loop drives handles of any kind (an FMU without gcc, a unit in process, a controller over
UDP). So the rule -- which unit sees which outputs, and where a non-finite output stops
the step -- is this one table, and each executor only maps an operation to its medium's
call. The tests that compare the loops bit for bit check that they do.

Operations (one row ``(operation, unit)`` each; units are positions in the master's
order):

* :data:`SET_INPUTS`: gather the unit's inputs from the bus and set them;
* :data:`DO_STEP`: step the unit from ``t`` over ``h``;
* :data:`GET_OUTPUTS`: read its outputs into the bus;
* :data:`STOP_IF_NOT_FINITE`: end the step's exchange if the unit's outputs hold a NaN or
  an infinity (their sum of squares is not finite): a NaN goes no further than the unit
  that made it.

A failing call ends the step at that operation (the executor reports the unit and the
operation).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["DO_STEP", "GET_OUTPUTS", "OPERATIONS", "SET_INPUTS", "STOP_IF_NOT_FINITE",
           "exchange_schedule"]

#: The operations, by code (the C exchange and the native loop use the same numbers).
OPERATIONS = ("set inputs", "do step", "get outputs", "stop if not finite")
SET_INPUTS, DO_STEP, GET_OUTPUTS, STOP_IF_NOT_FINITE = range(len(OPERATIONS))


def exchange_schedule(n_units: int, coupling: str) -> NDArray[np.int32]:
    """The operations of one macro step over ``n_units`` units in the master's order.

    Parameters
    ----------
    n_units : int
        Number of units.
    coupling : {"gauss-seidel", "jacobi"}
        **Gauss-Seidel**: unit by unit, set its inputs (the newest outputs of the units
        before it in this step), step it, get its outputs, stop on a non-finite one.
        **Jacobi**: every unit's inputs from the previous step's outputs, then every
        step, then every output.

    Returns
    -------
    ndarray of int32, shape (n_ops, 2)
        Rows ``(operation, unit)``.

    Raises
    ------
    ValueError
        An unknown coupling.
    """
    units = range(n_units)
    if coupling == "jacobi":
        rows = ([(SET_INPUTS, u) for u in units] + [(DO_STEP, u) for u in units]
                + [(GET_OUTPUTS, u) for u in units])
    elif coupling == "gauss-seidel":
        rows = [(op, u) for u in units
                for op in (SET_INPUTS, DO_STEP, GET_OUTPUTS, STOP_IF_NOT_FINITE)]
    else:
        raise ValueError(f"simulation.coupling: expected \"gauss-seidel\" or \"jacobi\", "
                         f"got {coupling!r}")
    return np.array(rows, dtype=np.int32).reshape(-1, 2)
