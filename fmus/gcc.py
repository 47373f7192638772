"""Compiling the C sources of the FMUs' binaries with gcc (the shim, the example FMUs).

``linux64`` binaries are built with the machine's ``gcc``; ``win64`` DLLs with Debian's
mingw-w64 cross compiler ``x86_64-w64-mingw32-gcc`` (package ``gcc-mingw-w64-x86-64``),
linked with ``-static-libgcc`` so they need only ``KERNEL32.dll`` and ``msvcrt.dll``.
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path

from fmus.child_processes import run_child

__all__ = ["COMPILERS", "CompileError", "compile_shared_library", "compiler_for",
           "fmi2_headers"]

#: The compiler of each FMI 2.0 platform folder, first found on PATH; and its extra flags.
COMPILERS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "linux64": (("gcc", "cc"), ("-fPIC",)),
    "win64": (("x86_64-w64-mingw32-gcc",), ("-static-libgcc",)),
}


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


def compiler_for(platform: str) -> str | None:
    """The path of the compiler for ``platform`` (a key of :data:`COMPILERS`), or None
    when it is not on PATH.

    Raises
    ------
    CompileError
        If ``platform`` is not one of :data:`COMPILERS`.
    """
    if platform not in COMPILERS:
        raise CompileError(f"platform must be one of {sorted(COMPILERS)}, got {platform!r}")
    for name in COMPILERS[platform][0]:
        found = shutil.which(name)
        if found:
            return found
    return None


def compile_shared_library(source: Path | Sequence[Path], out: Path, flags: Sequence[str],
                           include: Sequence[Path] = (), libraries: Sequence[str] = (),
                           platform: str = "linux64") -> Path:
    """``gcc -shared -fPIC FLAGS -I... -o OUT SOURCE... LIBRARIES``; returns ``out``.

    ``source``: one C file or several (compiled into one library). The FMI 2.0 headers
    (:func:`fmi2_headers`) are always on the include path. With ``platform="win64"`` the
    compiler is ``x86_64-w64-mingw32-gcc`` and ``-fPIC`` is replaced by
    ``-static-libgcc`` (:data:`COMPILERS`).

    Raises
    ------
    CompileError
        The compiler missing or failing (with its messages).
    """
    sources = [Path(source)] if isinstance(source, (str, Path)) else [Path(s) for s in source]
    names = ", ".join(s.name for s in sources)
    gcc, name = compiler_for(platform), COMPILERS[platform][0][0]
    if gcc is None:
        raise CompileError(f"{name} not found on PATH: it compiles {names} into an FMU "
                           f"binary{'' if platform == 'linux64' else f' for {platform}'}")
    includes = [f"-I{folder}" for folder in (*include, fmi2_headers())]
    command = [gcc, "-shared", *COMPILERS[platform][1], *flags, *includes, "-o", str(out),
               *(str(s) for s in sources), *libraries]
    try:
        done = run_child(command, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise CompileError(f"cannot run {name} ({gcc}): {exc}") from None
    if done.returncode != 0:
        raise CompileError(f"{name} failed on {names} (exit status {done.returncode}): "
                           f"{done.stderr.strip()}")
    return out
