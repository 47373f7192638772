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

Each FMU carries a ``linux64`` binary (gcc) and, where Debian's mingw-w64 cross compiler
``x86_64-w64-mingw32-gcc`` is installed, a ``win64`` DLL built from the same C file
(:data:`fmus.gcc.COMPILERS`). The binaries need nothing but the C library at run time
(``libm``; ``KERNEL32.dll`` and ``msvcrt.dll`` on Windows), so the FMUs run in any FMI 2.0
host on linux64 and win64.
"""

from __future__ import annotations

import os
import tempfile
import uuid
import zipfile
from collections.abc import Sequence
from pathlib import Path

from fmus.gcc import CompileError, compile_shared_library, compiler_for

__all__ = ["OPERATION_SIGNALS_DIR", "OPERATION_SIGNALS_SOURCES", "PID_BOARD_DIR",
           "PID_BOARD_SOURCES", "PLATFORMS", "build_operation_signals", "build_pid_board",
           "default_platforms"]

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
#: The binaries an example FMU can carry: FMI 2.0 platform folder -> library suffix.
PLATFORMS = {"linux64": ".so", "win64": ".dll"}


def default_platforms() -> tuple[str, ...]:
    """``linux64``, and ``win64`` when its cross compiler is on PATH."""
    return ("linux64", *(["win64"] if compiler_for("win64") else []))


def _compile(source: Path, binary: Path, platform: str) -> None:
    """Compile ``source`` into the shared library ``binary`` for ``platform``."""
    compile_shared_library(source, binary, _CFLAGS, libraries=("-lm",), platform=platform)


def _build_c_fmu(identifier: str, sources: tuple[Path, ...], dest: Path,
                 platforms: Sequence[str] | None = None) -> Path:
    """Build ``dest/<identifier>.fmu`` from a C file and a model description.

    The FMU holds ``modelDescription.xml`` and ``binaries/<platform>/<identifier>.so``
    (``.dll`` for win64) for each of ``platforms`` (default :func:`default_platforms`);
    it is written under a temporary name in ``dest`` and renamed into place, so a reader
    never sees a partial FMU.
    """
    platforms = default_platforms() if platforms is None else tuple(platforms)
    for platform in platforms:
        if platform not in PLATFORMS:
            raise CompileError(f"platforms: each must be one of {sorted(PLATFORMS)}, got "
                               f"{platform!r}")
    if not platforms:
        raise CompileError(f"platforms: {identifier} needs at least one of "
                           f"{sorted(PLATFORMS)}")
    for source in sources:
        if not source.is_file():
            raise CompileError(f"{identifier} source not found: {source}")
    c_file, description = sources
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    target = dest / f"{identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix=f"{identifier.lower()}_build_") as tmp:
        binaries = {}
        for platform in platforms:
            name = f"binaries/{platform}/{identifier}{PLATFORMS[platform]}"
            binaries[name] = Path(tmp) / platform / f"{identifier}{PLATFORMS[platform]}"
            binaries[name].parent.mkdir()
            _compile(c_file, binaries[name], platform)
        partial = dest / f".{identifier}.{uuid.uuid4().hex}.fmu.tmp"
        try:
            with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
                archive.write(description, "modelDescription.xml")
                for name, binary in binaries.items():
                    archive.write(binary, name)
            os.replace(partial, target)
        finally:
            partial.unlink(missing_ok=True)
    return target


def build_pid_board(dest: Path, platforms: Sequence[str] | None = None) -> Path:
    """Build ``dest/PIDBoard.fmu`` from :data:`PID_BOARD_SOURCES`.

    The FMU holds ``modelDescription.xml``, ``binaries/linux64/PIDBoard.so``, compiled
    with gcc (``-O2 -std=gnu11 -Wall -shared -fPIC -ffp-contract=off``), and
    ``binaries/win64/PIDBoard.dll``, compiled from the same file with the same flags by
    ``x86_64-w64-mingw32-gcc`` (``-static-libgcc`` instead of ``-fPIC``). It is written
    under a temporary name in ``dest`` and renamed into place, so a reader never sees a
    partial FMU.

    Parameters
    ----------
    dest : Path
        Output folder (created if needed).
    platforms : sequence of str, optional
        The binaries to build, of ``"linux64"``, ``"win64"``; default
        :func:`default_platforms` (win64 only where its cross compiler is installed).

    Returns
    -------
    Path
        The FMU file.

    Raises
    ------
    CompileError
        If a source is missing, a compiler of ``platforms`` is missing or the
        compilation fails (with the compiler's messages).
    """
    return _build_c_fmu("PIDBoard", PID_BOARD_SOURCES, dest, platforms)


def build_operation_signals(dest: Path, platforms: Sequence[str] | None = None) -> Path:
    """Build ``dest/OperationSignals.fmu`` from :data:`OPERATION_SIGNALS_SOURCES`.

    Compiled like :func:`build_pid_board` (gcc ``-O2 -std=gnu11 -Wall -shared -fPIC
    -ffp-contract=off``, ``-lm``; the win64 DLL with mingw-w64) and written atomically
    the same way.

    Parameters
    ----------
    dest : Path
        Output folder (created if needed).
    platforms : sequence of str, optional
        As for :func:`build_pid_board`.

    Returns
    -------
    Path
        The FMU file.

    Raises
    ------
    CompileError
        If a source is missing, a compiler of ``platforms`` is missing or the
        compilation fails.
    """
    return _build_c_fmu("OperationSignals", OPERATION_SIGNALS_SOURCES, dest, platforms)
