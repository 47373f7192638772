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

The FMU's binary needs nothing but the C library at run time (``libm``), so it runs in
any FMI 2.0 host on linux64.
"""

from __future__ import annotations

import os
import tempfile
import uuid
import zipfile
from pathlib import Path

from fmus.gcc import CompileError, compile_shared_library

__all__ = ["PID_BOARD_DIR", "PID_BOARD_SOURCES", "build_pid_board"]

#: The PIDBoard's source folder.
PID_BOARD_DIR = Path(__file__).resolve().parent / "examples" / "pid_board"
#: What the PIDBoard FMU is built from: the C file and the model description.
PID_BOARD_SOURCES: tuple[Path, ...] = (
    PID_BOARD_DIR / "pid_board.c",
    PID_BOARD_DIR / "modelDescription.xml",
)
#: Model identifier (= binary and FMU file stem).
_IDENTIFIER = "PIDBoard"
#: gcc flags: no -ffast-math, no fused multiply-add, so the arithmetic is plain IEEE double.
_CFLAGS = ("-O2", "-std=gnu11", "-Wall", "-ffp-contract=off")


def _compile(source: Path, binary: Path) -> None:
    """Compile ``source`` into the shared library ``binary`` with gcc."""
    compile_shared_library(source, binary, _CFLAGS, libraries=("-lm",))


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
    for source in PID_BOARD_SOURCES:
        if not source.is_file():
            raise CompileError(f"{_IDENTIFIER} source not found: {source}")
    c_file, description = PID_BOARD_SOURCES
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    target = dest / f"{_IDENTIFIER}.fmu"
    with tempfile.TemporaryDirectory(prefix="pidboard_build_") as tmp:
        binary = Path(tmp) / f"{_IDENTIFIER}.so"
        _compile(c_file, binary)
        partial = dest / f".{_IDENTIFIER}.{uuid.uuid4().hex}.fmu.tmp"
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
                archive.write(description, "modelDescription.xml")
                archive.write(binary, f"binaries/linux64/{_IDENTIFIER}.so")
            os.replace(partial, target)
        finally:
            partial.unlink(missing_ok=True)
    return target
