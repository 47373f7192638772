"""The binary of a Python FMU: the project's FMI shim in front of pythonfmu's binary.

pythonfmu's prebuilt ``libpythonfmu-export.so`` needs a Python interpreter already in
the host process and finds its home from the host's ``PATH``; a C or C++ host has
neither. So every FMU's ``binaries/linux64/<modelIdentifier>.so`` is the project's
shim (``fmus/shim/msds_fmi2_shim.c`` and ``python_runtime.c``, compiled here with gcc),
which loads the Python recorded in ``resources/msds_python_runtime.txt``, imports the
unit, then loads pythonfmu's binary (shipped beside it under its own name, with its
license) and forwards every FMI call (see the C files' headers). Beside them,
``libmsds_fmi2_process.so`` (``fmus/shim/process_lock.c``) holds the one lock every
FMU's copy of the shim in a process shares.

The record names the FMU's GUID and the Python that built the FMU: its version, its
shared library, its home (``sys.base_prefix``) and the ``site-packages`` folders of the
building environment (where numpy is). So an FMU runs on the machine that built it, on
any machine with the same Python and environment paths, or wherever the environment
variables ``MSDS_FMU_PYTHON`` (another Python of the same version: its
``sys.base_prefix`` or its ``libpythonX.Y.so.1.0``) and ``MSDS_FMU_PACKAGES`` (package
folders with numpy, separated by ``:``) point it to.
"""

from __future__ import annotations

import os
import platform
import sys
import sysconfig
import zipfile
from importlib import metadata
from pathlib import Path
from xml.etree import ElementTree

from fmus.gcc import CompileError, compile_shared_library

__all__ = ["ENV_PACKAGES", "ENV_PYTHON", "INNER_BINARY", "PROCESS_LOCK_BINARY", "RUNTIME_FILE",
           "SHIM_SOURCES", "FMUBinaryError", "compile_shim", "install_binaries",
           "runtime_record", "shared_libpython"]

_SHIM = Path(__file__).with_name("shim")
#: The C sources of the shim (one library).
SHIM_SOURCES = (_SHIM / "msds_fmi2_shim.c", _SHIM / "python_runtime.c")
_PROCESS_LOCK_SOURCE = _SHIM / "process_lock.c"
#: The process lock every copy of the shim in a process shares, beside the shim.
PROCESS_LOCK_BINARY = "libmsds_fmi2_process.so"
#: Environment variables relocating the recorded Python and its package folders.
ENV_PYTHON, ENV_PACKAGES = "MSDS_FMU_PYTHON", "MSDS_FMU_PACKAGES"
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
    """Compile the shim into ``out`` (a ``.so``) with gcc, and the process lock beside it
    (:data:`PROCESS_LOCK_BINARY`); returns ``out``. No run path is recorded in either.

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
    flags = ("-O2", "-std=gnu11", "-Wall", "-Wextra", "-fvisibility=hidden")
    try:
        compile_shared_library(_PROCESS_LOCK_SOURCE, out.with_name(PROCESS_LOCK_BINARY), flags,
                               libraries=("-lpthread",))
        return compile_shared_library(SHIM_SOURCES, out, flags, include=(include, _SHIM),
                                      libraries=("-ldl", "-lpthread", "-lm"))
    except CompileError as exc:
        raise FMUBinaryError(str(exc)) from None


def _pythonfmu_license() -> str:
    try:
        text = metadata.distribution("pythonfmu").read_text("licenses/LICENSE")
    except metadata.PackageNotFoundError:
        text = None
    return text or "pythonfmu (https://github.com/NTNU-IHB/PythonFMU), MIT License\n"


def _guid(model_description: bytes) -> str:
    guid = ElementTree.fromstring(model_description).get("guid")
    if not guid:
        raise FMUBinaryError("modelDescription.xml has no guid attribute")
    return guid


def install_binaries(fmu: Path, model_identifier: str, shim: Path, record: str) -> None:
    """Rewrite a pythonfmu-built FMU in place: the shim as its linux64 binary.

    pythonfmu's linux64 binary is kept beside the shim as ``libpythonfmu-export.so``
    with its license, and the process lock (:data:`PROCESS_LOCK_BINARY`, found beside
    ``shim``) joins them; its win64 binary is dropped (the record names a Linux Python,
    so the FMU cannot run on Windows); the runtime record, with the GUID of the FMU's
    ``modelDescription.xml`` (the shim refuses any other), goes into ``resources``.
    """
    own = f"binaries/linux64/{model_identifier}.so"
    partial = fmu.with_name(fmu.name + ".part")
    with zipfile.ZipFile(fmu) as source, \
            zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as target:
        names = source.namelist()
        if own not in names:
            raise FMUBinaryError(f"{fmu.name}: pythonfmu wrote no {own}")
        guid = _guid(source.read("modelDescription.xml"))
        for name in names:
            if name.startswith("binaries/") and not name.startswith("binaries/linux64/"):
                continue
            data = source.read(name)
            target.writestr(f"binaries/linux64/{INNER_BINARY}" if name == own else name, data)
        target.write(shim, own)
        target.write(shim.with_name(PROCESS_LOCK_BINARY), f"binaries/linux64/{PROCESS_LOCK_BINARY}")
        target.writestr(f"binaries/linux64/{_LICENSE}", _pythonfmu_license())
        target.writestr(f"resources/{RUNTIME_FILE}", f"{record}guid={guid}\n")
    os.replace(partial, fmu)
