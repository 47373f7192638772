"""The binary of a Python FMU: the project's FMI shim in front of pythonfmu's binary.

pythonfmu's prebuilt ``libpythonfmu-export.so`` needs a Python interpreter already in
the host process and finds its home from the host's ``PATH``; a C or C++ host has
neither. So every FMU's ``binaries/linux64/<modelIdentifier>.so`` is the project's
shim (``fmus/shim/msds_fmi2_shim.c``, compiled here with gcc), which loads the Python
recorded in ``resources/msds_python_runtime.txt``, imports the unit, then loads
pythonfmu's binary (shipped beside it under its own name, with its license) and
forwards every FMI call (see the C file's header).

The record names the Python that built the FMU: its version, its shared library, its
home (``sys.base_prefix``) and the ``site-packages`` folders of the building
environment (where numpy, scipy and numba are). So an FMU runs on the machine that
built it, or on any machine with the same Python and environment paths.
"""

from __future__ import annotations

import os
import platform
import sys
import sysconfig
import zipfile
from importlib import metadata
from pathlib import Path

from fmus.gcc import CompileError, compile_shared_library

__all__ = ["INNER_BINARY", "RUNTIME_FILE", "SHIM_SOURCE", "FMUBinaryError", "compile_shim",
           "install_binaries", "runtime_record", "shared_libpython"]

SHIM_SOURCE = Path(__file__).with_name("shim") / "msds_fmi2_shim.c"
#: The record the shim reads, in the FMU's ``resources`` folder.
RUNTIME_FILE = "msds_python_runtime.txt"
#: pythonfmu's binary, renamed, beside the shim in ``binaries/linux64``.
INNER_BINARY = "libpythonfmu-export.so"
_LICENSE = "LICENSE.pythonfmu.txt"


class FMUBinaryError(RuntimeError):
    """The FMU binary cannot be made here (no gcc, no headers, unsupported platform)."""


def shared_libpython() -> str:
    """Absolute path of this Python's shared library, or ``""`` if it has none.

    Looked for under ``LIBDIR`` and the multiarch library folder, by the soname the
    interpreter was built with (``libpython3.11.so.1.0``).
    """
    names = [sysconfig.get_config_var(k) for k in ("INSTSONAME", "LDLIBRARY")]
    folders = [sysconfig.get_config_var("LIBDIR") or ""]
    multiarch = sysconfig.get_config_var("MULTIARCH")
    if multiarch:
        folders.append(f"/usr/lib/{multiarch}")
    for folder in folders:
        for name in names:
            if folder and name and name.endswith((".so", ".so.1", ".so.1.0")) \
                    and (Path(folder) / name).is_file():
                return str(Path(folder) / name)
    return ""


def runtime_record() -> str:
    """The text of ``msds_python_runtime.txt`` for the running Python.

    ``python_version`` (major.minor), ``libpython``, ``home`` and one ``site`` line per
    package folder on ``sys.path`` (``site-packages`` / ``dist-packages``), in order.
    """
    sites = [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")
             and Path(p).is_dir()]
    lines = [
        "# Written by msds build: the Python this FMU's units run in (read by its binary).",
        f"python_version={sys.version_info.major}.{sys.version_info.minor}",
        f"python_full_version={platform.python_version()}",
        f"libpython={shared_libpython()}",
        f"home={sys.base_prefix}",
        *(f"site={p}" for p in dict.fromkeys(sites)),
    ]
    return "\n".join(lines) + "\n"


def compile_shim(out: Path) -> Path:
    """Compile the shim into ``out`` (a ``.so``) with gcc; returns ``out``.

    Raises
    ------
    FMUBinaryError
        Not Linux x86-64, no Python headers, or no gcc / a compile error (with gcc's text).
    """
    if not sys.platform.startswith("linux") or platform.machine() not in ("x86_64", "AMD64"):
        raise FMUBinaryError(f"the FMU binary is built for linux64 only, not {sys.platform} "
                             f"{platform.machine()}")
    include = Path(sysconfig.get_paths()["include"])
    if not (include / "Python.h").is_file():
        raise FMUBinaryError(f"Python.h not found in {include}: install the Python headers")
    try:
        return compile_shared_library(
            SHIM_SOURCE, out, ("-O2", "-std=gnu11", "-Wall", "-fvisibility=hidden"),
            include=(include,), libraries=("-ldl", "-lpthread", "-lm"))
    except CompileError as exc:
        raise FMUBinaryError(str(exc)) from None


def _pythonfmu_license() -> str:
    try:
        text = metadata.distribution("pythonfmu").read_text("licenses/LICENSE")
    except metadata.PackageNotFoundError:
        text = None
    return text or "pythonfmu (https://github.com/NTNU-IHB/PythonFMU), MIT License\n"


def install_binaries(fmu: Path, model_identifier: str, shim: Path, record: str) -> None:
    """Rewrite a pythonfmu-built FMU in place: the shim as its linux64 binary.

    pythonfmu's linux64 binary is kept beside the shim as ``libpythonfmu-export.so``
    with its license; its win64 binary is dropped (the record names a Linux Python, so
    the FMU cannot run on Windows); the runtime record goes into ``resources``.
    """
    own = f"binaries/linux64/{model_identifier}.so"
    partial = fmu.with_name(fmu.name + ".part")
    with zipfile.ZipFile(fmu) as source, \
            zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as target:
        names = source.namelist()
        if own not in names:
            raise FMUBinaryError(f"{fmu.name}: pythonfmu wrote no {own}")
        for name in names:
            if name.startswith("binaries/") and not name.startswith("binaries/linux64/"):
                continue
            data = source.read(name)
            target.writestr(f"binaries/linux64/{INNER_BINARY}" if name == own else name, data)
        target.write(shim, own)
        target.writestr(f"binaries/linux64/{_LICENSE}", _pythonfmu_license())
        target.writestr(f"resources/{RUNTIME_FILE}", record)
    os.replace(partial, fmu)
