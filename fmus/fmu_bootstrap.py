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
import sys
import threading

__all__ = ["SHIPPED_PACKAGES", "forget_deleted_packages", "prepare_packages",
           "report_error_status", "share_packages", "take_error_status"]

#: Top-level packages the FMUs ship in their ``resources`` folder (each FMU a part).
SHIPPED_PACKAGES = ("pythonfmu", "fmus", "rotor_fe", "amb_nmcm", "controller")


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


def prepare_packages(resources: str) -> None:
    """Make the shipped packages of the FMU whose ``resources`` folder is given importable.

    :func:`forget_deleted_packages`, then :func:`share_packages`.
    """
    forget_deleted_packages()
    share_packages(resources)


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
