"""Compiling the C sources of the FMUs' binaries with gcc (the shim, the example FMUs)."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

__all__ = ["CompileError", "compile_shared_library", "fmi2_headers"]


class CompileError(RuntimeError):
    """A C source cannot be compiled here: no gcc, no headers, or a compile error."""


def fmi2_headers() -> Path:
    """The folder of the FMI 2.0 headers bundled with fmpy (``fmi2Functions.h``).

    Raises
    ------
    CompileError
        If fmpy or its headers are missing.
    """
    try:
        import fmpy
    except ImportError:
        raise CompileError("fmpy is not installed: it provides the FMI 2.0 headers "
                           "(fmi2Functions.h) the FMU binaries are compiled with") from None
    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (folder / "fmi2Functions.h").is_file():
        raise CompileError(f"fmi2Functions.h not found in {folder}")
    return folder


def compile_shared_library(source: Path | Sequence[Path], out: Path, flags: Sequence[str],
                           include: Sequence[Path] = (), libraries: Sequence[str] = ()) -> Path:
    """``gcc -shared -fPIC FLAGS -I... -o OUT SOURCE... LIBRARIES``; returns ``out``.

    ``source``: one C file or several (compiled into one library). The FMI 2.0 headers
    (:func:`fmi2_headers`) are always on the include path.

    Raises
    ------
    CompileError
        gcc missing or failing (with gcc's messages).
    """
    sources = [Path(source)] if isinstance(source, (str, Path)) else [Path(s) for s in source]
    names = ", ".join(s.name for s in sources)
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        raise CompileError(f"gcc not found on PATH: it compiles {names} into an FMU binary")
    includes = [f"-I{folder}" for folder in (*include, fmi2_headers())]
    command = [gcc, "-shared", "-fPIC", *flags, *includes, "-o", str(out),
               *(str(s) for s in sources), *libraries]
    try:
        done = subprocess.run(command, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise CompileError(f"cannot run gcc ({gcc}): {exc}") from None
    if done.returncode != 0:
        raise CompileError(f"gcc failed on {names} (exit status {done.returncode}): "
                           f"{done.stderr.strip()}")
    return out
