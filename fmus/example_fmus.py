"""Example vendor FMUs that are not Python FMUs: built from C sources with gcc.

``PIDBoard`` (``fmus/examples/pid_board/``) is a six-axis digital PID controller board,
FMI 2.0 co-simulation, written in plain C with its own variable names (inputs
``meas_1`` … ``meas_6``, outputs ``cmd_1`` … ``cmd_6``, parameters ``P``, ``I``, ``D``,
``Tf``, ``As``, ``Aa``, ``i_max``, ``Ts``). It computes what the built-in Controller unit
(:mod:`fmus.controller_unit`) computes, with the same floating-point operations in the
same order, so a run with it swapped in (``scenarios/fig10_pid_board.toml``) gives the
built-in controller's numbers bit for bit. :func:`build_pid_board` compiles it into
``<dest>/PIDBoard.fmu``; :data:`PID_BOARD_SOURCES` are the files the FMU is made of
(for a build digest).

``OperationSignals`` (``fmus/examples/operation_signals/``) is the master's pseudo unit
``operation`` as an FMU, for running an exported SSP in another engine
(:mod:`scenarios.runs.ssp_export`): no inputs; outputs ``omega_inner``, ``omega_outer``
(rad/s) and ``load_force`` (N); parameters for the speed, the speed ratio, a linear
run-up and the half-cosine load ramp. It computes the floating-point operations of
:func:`scenarios.runs.units_setup.operation_signals` in the same order; after
``fmi2DoStep(t, h)`` its outputs are the signals at ``t + h`` (on the grid
``t0 + k h``), after initialisation those at ``t0``, so a Jacobi host hands the rotor
the master's values (see the C file's header). :func:`build_operation_signals`
compiles it into ``<dest>/OperationSignals.fmu``.

The FMUs' binaries need nothing but the C library at run time (``libm``), so they run
in any FMI 2.0 host on linux64.
"""

from __future__ import annotations

import os
import tempfile
import uuid
import zipfile
from pathlib import Path

from fmus.gcc import CompileError, compile_shared_library

__all__ = ["OPERATION_SIGNALS_DIR", "OPERATION_SIGNALS_SOURCES", "PID_BOARD_DIR",
           "PID_BOARD_SOURCES", "build_operation_signals", "build_pid_board"]

#: The PIDBoard's source folder.
PID_BOARD_DIR = Path(__file__).resolve().parent / "examples" / "pid_board"
#: What the PIDBoard FMU is built from: the C file and the model description.
PID_BOARD_SOURCES: tuple[Path, ...] = (
    PID_BOARD_DIR / "pid_board.c",
    PID_BOARD_DIR / "modelDescription.xml",
)
#: The OperationSignals' source folder.
OPERATION_SIGNALS_DIR = Path(__file__).resolve().parent / "examples" / "operation_signals"
#: What the OperationSignals FMU is built from: the C file and the model description.
OPERATION_SIGNALS_SOURCES: tuple[Path, ...] = (
    OPERATION_SIGNALS_DIR / "operation_signals.c",
    OPERATION_SIGNALS_DIR / "modelDescription.xml",
)
#: gcc flags: no -ffast-math, no fused multiply-add, so the arithmetic is plain IEEE double.
_CFLAGS = ("-O2", "-std=gnu11", "-Wall", "-ffp-contract=off")


def _compile(source: Path, binary: Path) -> None:
    """Compile ``source`` into the shared library ``binary`` with gcc."""
    compile_shared_library(source, binary, _CFLAGS, libraries=("-lm",))


def _build_c_fmu(identifier: str, sources: tuple[Path, ...], dest: Path) -> Path:
    """Build ``dest/<identifier>.fmu`` from a C file and a model description.

    The FMU holds ``modelDescription.xml`` and ``binaries/linux64/<identifier>.so``; it
    is written under a temporary name in ``dest`` and renamed into place, so a reader
    never sees a partial FMU.
    """
    for source in sources:
        if not source.is_file():
            raise CompileError(f"{identifier} source not found: {source}")
    c_file, description = sources
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    target = dest / f"{identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix=f"{identifier.lower()}_build_") as tmp:
        binary = Path(tmp) / f"{identifier}.so"
        _compile(c_file, binary)
        partial = dest / f".{identifier}.{uuid.uuid4().hex}.fmu.tmp"
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
                archive.write(description, "modelDescription.xml")
                archive.write(binary, f"binaries/linux64/{identifier}.so")
            os.replace(partial, target)
        finally:
            partial.unlink(missing_ok=True)
    return target


def build_pid_board(dest: Path) -> Path:
    """Build ``dest/PIDBoard.fmu`` from :data:`PID_BOARD_SOURCES`.

    The FMU holds ``modelDescription.xml`` and ``binaries/linux64/PIDBoard.so``,
    compiled with gcc (``-O2 -std=gnu11 -Wall -shared -fPIC -ffp-contract=off``). It is
    written under a temporary name in ``dest`` and renamed into place, so a reader
    never sees a partial FMU.

    Parameters
    ----------
    dest : Path
        Output folder (created if needed).

    Returns
    -------
    Path
        The FMU file.

    Raises
    ------
    CompileError
        If a source is missing, gcc is missing or the compilation fails (with gcc's
        messages).
    """
    return _build_c_fmu("PIDBoard", PID_BOARD_SOURCES, dest)


def build_operation_signals(dest: Path) -> Path:
    """Build ``dest/OperationSignals.fmu`` from :data:`OPERATION_SIGNALS_SOURCES`.

    Compiled like :func:`build_pid_board` (gcc ``-O2 -std=gnu11 -Wall -shared -fPIC
    -ffp-contract=off``, ``-lm``) and written atomically the same way.

    Parameters
    ----------
    dest : Path
        Output folder (created if needed).

    Returns
    -------
    Path
        The FMU file.

    Raises
    ------
    CompileError
        If a source is missing, gcc is missing or the compilation fails.
    """
    return _build_c_fmu("OperationSignals", OPERATION_SIGNALS_SOURCES, dest)
