"""First thing every FMU script runs, before any shipped package is imported.

Shipped at the root of each FMU's ``resources`` folder as the top-level module
``msds_fmu_bootstrap`` (see :func:`fmus.build.build_fmus`), so that it can be imported
before the packages it looks after. Every FMU script starts with::

    import ctypes
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))
    import msds_fmu_bootstrap
    msds_fmu_bootstrap.prepare_packages(os.path.dirname(os.path.abspath(__file__)))

The first line is needed because pythonfmu 0.7 executes the script once more in its
module's globals at every ``fmi2Instantiate``, then releases a reference to them it does
not own: the second instance of an FMU in a process would crash. Taking one reference
per execution balances it (a fixed pythonfmu would only leak one reference to a module
dict). It has to be in the script itself, so it is not a function here.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import threading

__all__ = ["DIGEST_FILE", "KERNEL_FILES", "SHIPPED_PACKAGES", "cache_homes", "cache_roots",
           "forget_deleted_packages", "mark_used", "prepare_packages", "report_error_status",
           "share_packages", "stable_packages", "take_error_status"]

#: File at the resources root naming the content of the FMU's packages (written by the
#: build): the key of their stable copy.
DIGEST_FILE = "msds_packages.sha256"
#: Script module -> the stable folder its first execution chose (pythonfmu executes a
#: script again in its old globals, whose ``__file__`` may name a deleted folder).
_STABLE: dict[str, str] = {}

#: Top-level packages the FMUs ship in their ``resources`` folder (each FMU a part).
SHIPPED_PACKAGES = ("pythonfmu", "fmus", "kernels", "rotor_fe", "amb_nmcm",
                    "controller")
#: Name start of the files of the ahead-of-time compiled kernels at the resources root
#: (``kernels.compiled_kernel.AOT_MODULE``: the extension module and its manifest).
KERNEL_FILES = "msds_kernels"


#: FMI status of the last unit error, per thread: the channel from the slave to the FMU's
#: binary (``fmus/shim``), which pythonfmu leaves without (it returns fmi2Fatal for any
#: exception).
_ERROR_STATUS = threading.local()
FMI2_ERROR, FMI2_FATAL = 3, 4


def report_error_status(status: int) -> None:
    """Record the FMI status the call that is about to fail should return (3 = fmi2Error)."""
    _ERROR_STATUS.value = status


def take_error_status() -> int:
    """The status recorded by :func:`report_error_status` in this thread (then cleared);
    fmi2Fatal if none was. Called by the FMU's binary after pythonfmu returned fmi2Fatal."""
    status = getattr(_ERROR_STATUS, "value", FMI2_FATAL)
    _ERROR_STATUS.value = FMI2_FATAL
    return status


def prepare_packages(resources: str, script: str = "") -> None:
    """Make the shipped packages of the FMU whose ``resources`` folder is given importable.

    Puts their stable copy (:func:`stable_packages`) first on ``sys.path``, then
    :func:`forget_deleted_packages` and :func:`share_packages`. ``script`` names the
    calling FMU script (its module name) so that a later execution of it reuses the
    folder the first one chose.
    """
    folder = _STABLE.get(script) or stable_packages(resources)
    if script:
        _STABLE[script] = folder
    if folder not in sys.path:
        sys.path.insert(0, folder)
    forget_deleted_packages()
    share_packages(folder)


def cache_homes() -> list[str]:
    """The project's cache folders, in order of preference:
    ``$XDG_CACHE_HOME/msds-cosim`` (default ``~/.cache/msds-cosim``), then
    ``msds-cosim-<uid>`` in the temporary directory (where the first is not writable)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return [os.path.join(base, "msds-cosim"),
            os.path.join(tempfile.gettempdir(), f"msds-cosim-{os.getuid()}")]


def cache_roots() -> list[str]:
    """Where stable package copies may live, in order of preference."""
    roots = [os.environ["MSDS_FMU_CACHE"]] if os.environ.get("MSDS_FMU_CACHE") else []
    return roots + [os.path.join(home, "fmu-packages") for home in cache_homes()]


def mark_used(copy: str) -> None:
    """Stamp a stable package copy as used now (its :data:`DIGEST_FILE`'s modification
    time: what ``fmus.cache_pruning`` judges its age by)."""
    try:
        os.utime(os.path.join(copy, DIGEST_FILE))
    except OSError:
        pass


def stable_packages(resources: str) -> str:
    """A folder holding this FMU's packages that outlives the FMU's extracted copy.

    The packages are copied once per content (the build's :data:`DIGEST_FILE`) to
    ``$MSDS_FMU_CACHE``, ``$XDG_CACHE_HOME/msds-cosim/fmu-packages`` or
    ``~/.cache/msds-cosim/fmu-packages`` (or a folder in the temporary directory), with
    the ahead-of-time compiled kernels (:data:`KERNEL_FILES`); where those are missing,
    the machine code numba caches next to the copy serves every later process and
    every later extraction of the FMU, instead of compiling for seconds at each
    instantiation. ``resources`` itself if there is no digest or no writable place.
    """
    try:
        with open(os.path.join(resources, DIGEST_FILE), encoding="ascii") as fh:
            digest = fh.read().strip()
    except OSError:
        return resources
    packages = [p for p in SHIPPED_PACKAGES if os.path.isdir(os.path.join(resources, p))]
    for root in cache_roots():
        target = os.path.join(root, digest)
        if os.path.isfile(os.path.join(target, DIGEST_FILE)):
            mark_used(target)
            return target
        partial = f"{target}.{os.getpid()}.part"
        try:
            os.makedirs(root, exist_ok=True)
            shutil.rmtree(partial, ignore_errors=True)
            for package in packages:
                shutil.copytree(os.path.join(resources, package), os.path.join(partial, package),
                                ignore=shutil.ignore_patterns("__pycache__"))
            for name in os.listdir(resources):
                if name.startswith(KERNEL_FILES):
                    shutil.copy2(os.path.join(resources, name), partial)
            shutil.copy2(os.path.join(resources, DIGEST_FILE), partial)
            os.replace(partial, target)
            mark_used(target)
        except OSError:
            shutil.rmtree(partial, ignore_errors=True)
            if os.path.isfile(os.path.join(target, DIGEST_FILE)):  # another process won
                return target
            continue
        return target
    return resources


def share_packages(resources: str) -> None:
    """Let packages imported by another FMU find this FMU's modules too.

    Each FMU ships only the modules its unit imports (the Controller's ``fmus`` has no
    ``amb_unit``), but ``sys.modules`` is one per process: a package first imported
    from another FMU's ``resources`` would not find this FMU's submodules. This FMU's
    folder of every such package is appended to the package's ``__path__``.
    """
    for name, module in list(sys.modules.items()):
        paths = getattr(module, "__path__", None)
        if name.split(".")[0] not in SHIPPED_PACKAGES or not isinstance(paths, list):
            continue
        folder = os.path.join(resources, *name.split("."))
        if os.path.isdir(folder) and folder not in paths:
            paths.append(folder)


def forget_deleted_packages() -> None:
    """Drop shipped packages imported from a folder that no longer exists.

    The FMUs of this project put their ``resources`` first on ``sys.path``; in one
    process the first FMU loaded provides a package (and :func:`share_packages` lets
    later FMUs add their modules to it). If a module of a package was loaded from an
    extracted folder deleted since (fmpy's ``simulate_fmu`` does so), the package can
    neither import its submodules nor find the model data any more: the whole package
    is then imported again from this FMU's ``resources``. Otherwise only the deleted
    folders are removed from the package paths.
    """
    for name in SHIPPED_PACKAGES:
        tree = [k for k in sys.modules if k == name or k.startswith(f"{name}.")]
        files = [getattr(sys.modules[k], "__file__", None) for k in tree]
        if any(f is not None and not os.path.isfile(f) for f in files):
            for key in tree:
                del sys.modules[key]
            continue
        for key in tree:
            paths = getattr(sys.modules[key], "__path__", None)
            if isinstance(paths, list):
                paths[:] = [p for p in paths if os.path.isdir(p)]
