"""First thing every FMU script runs, before any shipped package is imported.

Shipped at the root of each FMU's ``resources`` folder as the top-level module
``msds_fmu_bootstrap`` (see :func:`fmus.build.build_fmus`), so that it can be imported
before the packages it looks after. Every FMU script starts with::

    import ctypes
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(globals()))
    import msds_fmu_bootstrap
    msds_fmu_bootstrap.forget_deleted_packages()

The first line is needed because pythonfmu 0.7 executes the script once more in its
module's globals at every ``fmi2Instantiate``, then releases a reference to them it does
not own: the second instance of an FMU in a process would crash. Taking one reference
per execution balances it (a fixed pythonfmu would only leak one reference to a module
dict). It has to be in the script itself, so it is not a function here.
"""

from __future__ import annotations

import os
import sys

__all__ = ["SHIPPED_PACKAGES", "forget_deleted_packages"]

#: Top-level packages the FMUs ship in their ``resources`` folder.
SHIPPED_PACKAGES = ("pythonfmu", "fmus", "rotor_fe", "amb_nmcm", "controller", "scenarios")


def forget_deleted_packages() -> None:
    """Drop shipped packages imported from a folder that no longer exists.

    All FMUs of this project ship the same packages and put their ``resources`` first
    on ``sys.path``; in one process the first FMU loaded provides them. If that FMU's
    extracted folder has been deleted since (fmpy's ``simulate_fmu`` does so), its
    packages cannot import their submodules or find the model data any more: they
    are then imported again from this FMU's ``resources``.
    """
    for name in SHIPPED_PACKAGES:
        package = sys.modules.get(name)
        if package is None or all(os.path.isdir(p) for p in getattr(package, "__path__", ())):
            continue
        for key in [k for k in sys.modules if k == name or k.startswith(f"{name}.")]:
            del sys.modules[key]
