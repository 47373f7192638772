"""Compiled kernels: numba's machine code, compiled at the first call or ahead of time.

Every nopython function of the physics packages (the Newmark step, the NMCM and linear
force laws, the six-axis PID) and of the units is decorated with :func:`kernel`. Where
it was imported from decides what it becomes:

* **In a source tree** (the repository, an installed package): a numba dispatcher,
  ``numba.njit(cache=True)``, exactly as if decorated with it. numba is imported then.
* **In an FMU's packages that ship ahead-of-time compiled kernels**: the FMU build
  (:mod:`fmus.kernel_export`) compiles each unit's entry kernels with ``numba.pycc``
  into one extension module, ``msds_kernels<suffix>`` at the root of the packages,
  listed in ``msds_kernels.json`` with the SHA-256 of every source file it was
  compiled from. If every listed file is unchanged, the decorated function becomes a
  :class:`Kernel` that calls the compiled twin: **numba is not imported**, and a fresh
  process starts the FMUs in a fraction of a second instead of the 1.3-2 s numba's
  import and its first cached-kernel load cost.

A :class:`Kernel` stays usable from numba (it has a ``_numba_type_``): a jitted function
of another source tree that calls it compiles it from its Python source, so packages of
an FMU and of the repository may be mixed in one process (a test session, a master
hosting FMUs in its own interpreter). A kernel the FMU's compiled module does not hold
(never reached by the build's runs of the unit) is compiled by numba at its first call.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = ["AOT_MANIFEST", "AOT_MODULE", "Kernel", "compiled_twins", "export_name", "kernel",
           "source_sha256"]

#: Name of the extension module holding the ahead-of-time compiled kernels.
AOT_MODULE = "msds_kernels"
#: Its manifest, next to it: module file, compiled kernels, source digests.
AOT_MANIFEST = f"{AOT_MODULE}.json"

#: Packages root -> its compiled kernels by qualified name ({} when it has none).
_TWINS: dict[Path, dict[str, Callable[..., Any]]] = {}


def export_name(qualified_name: str) -> str:
    """C-identifier symbol of a kernel in the compiled module (``a.b.f`` -> ``a__b__f``)."""
    return qualified_name.replace(".", "__")


def source_sha256(path: Path) -> str:
    """SHA-256 (hex) of a source file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _packages_root(module_name: str) -> Path | None:
    """The folder on ``sys.path`` the module ``module_name`` was imported from."""
    module = sys.modules.get(module_name)
    file = getattr(module, "__file__", None)
    if not file:
        return None
    path = Path(file).resolve()
    depth = module_name.count(".") + (1 if path.stem == "__init__" else 0)
    return path.parents[depth]


def _load_twins(root: Path) -> dict[str, Callable[..., Any]]:
    """The compiled kernels shipped at ``root``, or {} if none are, or they are stale."""
    manifest_path = root / AOT_MANIFEST
    if not manifest_path.is_file():
        return {}
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        module_file = root / manifest["module_file"]
        if not any(module_file.name.endswith(s)
                   for s in importlib.machinery.EXTENSION_SUFFIXES):
            return {}  # built for another Python
        for rel, digest in manifest["sources"].items():
            if source_sha256(root / rel) != digest:
                warnings.warn(f"{manifest_path}: {rel} changed since its kernels were "
                              "compiled; compiling them with numba instead", stacklevel=3)
                return {}
        spec = importlib.util.spec_from_file_location(AOT_MODULE, module_file)
        module: ModuleType = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return {name: getattr(module, symbol) for name, symbol in manifest["kernels"].items()}
    except (OSError, ValueError, KeyError, ImportError, AttributeError) as exc:
        warnings.warn(f"{manifest_path}: compiled kernels not loaded ({exc}); compiling "
                      "them with numba instead", stacklevel=3)
        return {}


def compiled_twins(root: Path) -> dict[str, Callable[..., Any]]:
    """The ahead-of-time compiled kernels of the packages at ``root`` (qualified name ->
    function), read once per process; {} if there are none (a source tree)."""
    root = Path(root).resolve()
    if root not in _TWINS:
        _TWINS[root] = _load_twins(root)
    return _TWINS[root]


def _njit(func: Callable[..., Any]) -> Callable[..., Any]:
    from numba import njit

    return njit(cache=True)(func)


class Kernel:
    """A kernel of an FMU's packages: calls its compiled twin, numba-typed as its source.

    Parameters
    ----------
    py_func : callable
        The Python source of the kernel (numba nopython subset).
    twin : callable or None
        Its ahead-of-time compiled twin; None: compiled by numba at the first call.
    """

    def __init__(self, py_func: Callable[..., Any], twin: Callable[..., Any] | None) -> None:
        self.py_func = py_func
        self._twin = twin
        self._dispatcher: Callable[..., Any] | None = None
        self.__name__ = py_func.__name__
        self.__qualname__ = py_func.__qualname__
        self.__doc__ = py_func.__doc__

    @property
    def compiled(self) -> bool:
        """True if calls run the ahead-of-time compiled twin (numba not needed)."""
        return self._twin is not None

    def dispatcher(self) -> Callable[..., Any]:
        """The numba dispatcher of the source (made at the first request)."""
        if self._dispatcher is None:
            self._dispatcher = _njit(self.py_func)
        return self._dispatcher

    @property
    def _numba_type_(self) -> Any:  # a jitted caller types this global as its dispatcher
        from numba import types

        return types.Dispatcher(self.dispatcher())

    def __call__(self, *args: Any) -> Any:
        if self._twin is None:
            self._twin = self.dispatcher()
        return self._twin(*args)

    def __repr__(self) -> str:
        how = "compiled ahead of time" if self.compiled else "numba at first call"
        return f"<Kernel {self.py_func.__module__}.{self.__qualname__} ({how})>"


def kernel(func: Callable[..., Any]) -> Callable[..., Any]:
    """Decorator of a nopython kernel: ``numba.njit(cache=True)``, or its compiled twin.

    In a source tree, returns numba's dispatcher. In packages shipping compiled kernels
    (see the module docstring), returns a :class:`Kernel` calling the compiled twin, or
    compiling with numba at the first call if the twin was not built.
    """
    root = _packages_root(func.__module__)
    twins = compiled_twins(root) if root is not None else {}
    if not twins:
        return _njit(func)
    return Kernel(func, twins.get(f"{func.__module__}.{func.__qualname__}"))
