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

import hashlib
import os
import re
import shutil
import sys
import tempfile
import threading

__all__ = ["DIGEST_FILE", "KERNEL_FILES", "SHIPPED_PACKAGES", "PackageConflictError",
           "cache_homes", "cache_roots", "check_loaded_modules",
           "content_digest", "forget_deleted_packages", "mark_used", "prepare_packages",
           "report_error_status", "share_packages", "shipped_files", "stable_packages",
           "take_error_status"]

#: File at the resources root with the :func:`content_digest` of the FMU's packages as
#: built (written by the build); compared with their content at every start.
DIGEST_FILE = "msds_packages.sha256"
#: (script module, resources folder) -> the stable folder its first execution chose
#: (pythonfmu executes a script again in its old globals, whose ``__file__`` may name a
#: deleted folder); another FMU of the same script has other resources, its own entry.
_STABLE: dict[tuple[str, str], str] = {}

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
    folder = _STABLE.get((script, resources)) or stable_packages(resources)
    if script:
        _STABLE[(script, resources)] = folder
    if folder not in sys.path:
        sys.path.insert(0, folder)
    forget_deleted_packages()
    check_loaded_modules(folder, resources)
    share_packages(folder)


class PackageConflictError(ImportError):
    """A module another FMU loaded into this process differs from this FMU's own."""


#: (loaded file, this FMU's file) pairs already found equal in this process.
_SAME: set[tuple[str, str]] = set()


def _relative_file(name: str, path: str) -> str:
    """The path of module ``name``'s file ``path`` relative to its top package's parent."""
    parts = os.path.normpath(path).split(os.sep)
    depth = name.count(".") + (2 if parts[-1].startswith("__init__.") else 1)
    return "/".join(parts[-depth:])


def check_loaded_modules(folder: str, resources: str) -> None:
    """Refuse to share modules of another content with FMUs already loaded in this process.

    ``sys.modules`` is one per process: the first FMU to import a shipped module
    provides it to every later one. A later FMU whose own copy (``folder``) of a module
    already loaded holds other bytes (a modified FMU, or one of another msds version)
    would run the loaded code instead of its own, or make the loaded FMUs run its code
    if the modules were replaced. Neither happens: this FMU is refused.

    Raises
    ------
    PackageConflictError
        One line naming the FMU, the module file and where the loaded one came from;
        pythonfmu reports it and ``fmi2Instantiate`` returns NULL.
    """
    for name, module in list(sys.modules.items()):
        top = name.split(".")[0]
        loaded = getattr(module, "__file__", None)
        if top not in SHIPPED_PACKAGES or not isinstance(loaded, str) \
                or not os.path.isfile(loaded):
            continue
        rel = _relative_file(name, loaded)
        root = loaded[: -len(rel) - 1] if loaded.replace(os.sep, "/").endswith(rel) else ""
        if not os.path.isfile(os.path.join(root, DIGEST_FILE)):
            continue  # not an FMU's packages (a source tree, as a build imports the script)
        ours = os.path.join(folder, *rel.split("/"))
        key = (os.path.realpath(loaded), os.path.realpath(ours))
        if key[0] == key[1] or key in _SAME or not os.path.isfile(ours):
            continue
        with open(loaded, "rb") as a, open(ours, "rb") as b:
            same = a.read() == b.read()
        if not same:
            raise PackageConflictError(
                f"msds: FMU {_fmu_name(resources)} ({resources}): its {rel} differs from "
                f"the one another FMU loaded into this process ({loaded}); FMUs of other "
                "content (a modified FMU, another msds version) cannot share one Python "
                "process: run it in a process of its own")
        _SAME.add(key)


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


def shipped_files(resources: str) -> list[tuple[str, str]]:
    """The files a stable copy of the FMU's packages holds: (relative path with ``/``,
    path), sorted by relative path.

    Every file of the :data:`SHIPPED_PACKAGES` folders at ``resources`` (byte code and
    ``__pycache__`` excluded) and the compiled kernels' files (:data:`KERNEL_FILES`) at
    its root.
    """
    found = []
    for package in SHIPPED_PACKAGES:
        for folder, dirs, files in os.walk(os.path.join(resources, package)):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            rel = os.path.relpath(folder, resources).replace(os.sep, "/")
            found += [(f"{rel}/{name}", os.path.join(folder, name)) for name in files
                      if not name.endswith(".pyc")]
    found += [(name, os.path.join(resources, name)) for name in os.listdir(resources)
              if name.startswith(KERNEL_FILES) and os.path.isfile(os.path.join(resources, name))]
    return sorted(found)


def content_digest(files: list[tuple[str, str]]) -> str:
    """SHA-256 (hex) of files given as (relative path, path): each one's relative path,
    length and bytes, in the order given (:func:`shipped_files` sorts them).

    The key of a stable copy, computed from what the FMU ships at every start (about
    1 MB per FMU, 1-2 ms, ``benchmarks/bench_cache_verify.py``): the build writes the
    same digest into :data:`DIGEST_FILE` (``fmus.build``), which is compared with it,
    never trusted.
    """
    digest = hashlib.sha256()
    for rel, path in files:
        with open(path, "rb") as fh:
            data = fh.read()
        digest.update(f"{rel}\0{len(data)}\0".encode())
        digest.update(data)
    return digest.hexdigest()


#: Content digests already warned about in this process (one warning each).
_WARNED: set[str] = set()


def _fmu_name(resources: str) -> str:
    """The model name of the FMU extracted above ``resources`` (its model description's,
    else its binary's: a host may extract only ``binaries`` and ``resources``), else the
    extraction folder's name."""
    top = os.path.dirname(os.path.abspath(resources))
    try:
        with open(os.path.join(top, "modelDescription.xml"), "rb") as fh:
            found = re.search(rb'<fmiModelDescription[^>]*?\smodelName="([^"]*)"',
                              fh.read(1 << 16))
        if found:
            return found.group(1).decode("utf-8", "replace")
    except OSError:
        pass
    try:
        for platform in sorted(os.listdir(os.path.join(top, "binaries"))):
            for name in sorted(os.listdir(os.path.join(top, "binaries", platform))):
                stem, ext = os.path.splitext(name)
                if ext in (".so", ".dll", ".dylib") and not stem.startswith("lib"):
                    return stem
    except OSError:
        pass
    return os.path.basename(top)


def _warn(resources: str, key: str, text: str) -> None:
    """One line on standard error, once per ``key`` and process, naming the FMU."""
    if key in _WARNED:
        return
    _WARNED.add(key)
    try:
        sys.stderr.write(f"msds: warning: FMU {_fmu_name(resources)} ({resources}): {text}\n")
        sys.stderr.flush()
    except (OSError, AttributeError, ValueError):  # no usable stderr in this host
        pass


def _holds(copy: str, files: list[tuple[str, str]]) -> bool:
    """True if the stable copy ``copy`` has each of ``files`` with its size (a copy
    damaged since it was made, e.g. a file truncated, is not used)."""
    try:
        return all(os.path.getsize(os.path.join(copy, rel)) == os.path.getsize(path)
                   for rel, path in files)
    except OSError:
        return False


def _make_copy(resources: str, files: list[tuple[str, str]], key: str, root: str) -> str:
    """Copy ``files`` to ``root/key`` through a partial folder renamed into place, the
    copy checked against ``key`` first. Raises OSError if it cannot."""
    target = os.path.join(root, key)
    partial = f"{target}.{os.getpid()}.part"
    os.makedirs(root, exist_ok=True)
    shutil.rmtree(partial, ignore_errors=True)
    try:
        os.makedirs(partial)
        copied = []
        for rel, path in files:
            dest = os.path.join(partial, *rel.split("/"))
            os.makedirs(os.path.dirname(dest), exist_ok=True)
            shutil.copy2(path, dest)
            copied.append((rel, dest))
        if content_digest(copied) != key:
            raise OSError(f"{resources} changed while it was copied")
        with open(os.path.join(partial, DIGEST_FILE), "w", encoding="ascii") as fh:
            fh.write(key + "\n")
        os.replace(partial, target)
    finally:
        shutil.rmtree(partial, ignore_errors=True)
    mark_used(target)
    return target


def _set_aside(target: str) -> None:
    """Remove a damaged stable copy: renamed to a partial folder's name first (so that
    a process still using it keeps its files, and pruning removes what is left)."""
    aside = f"{target}.{os.getpid()}.part"
    try:
        os.replace(target, aside)
    except OSError:
        return  # another process did, or it is gone
    shutil.rmtree(aside, ignore_errors=True)


def stable_packages(resources: str) -> str:
    """A folder holding this FMU's packages that outlives the FMU's extracted copy.

    The packages are copied once per content to ``$MSDS_FMU_CACHE``,
    ``$XDG_CACHE_HOME/msds-cosim/fmu-packages`` or ``~/.cache/msds-cosim/fmu-packages``
    (or a folder in the temporary directory), with the ahead-of-time compiled kernels
    (:data:`KERNEL_FILES`); where those are missing, the machine code numba caches next
    to the copy serves every later process and every later extraction of the FMU,
    instead of compiling for seconds at each instantiation.

    The copy is keyed by the :func:`content_digest` of the files the FMU ships,
    computed here at every start, not by the digest the FMU declares
    (:data:`DIGEST_FILE`): an FMU modified after its build (an edited module, kernel
    manifest or compiled kernel) gets a copy of its own, with one warning, and can
    never change the copy that the genuine FMU runs. A copy whose files no longer have
    the shipped sizes is replaced. ``resources`` itself if the FMU declares no digest
    (not built by ``fmus.build``) or there is no writable place.
    """
    try:
        with open(os.path.join(resources, DIGEST_FILE), encoding="ascii") as fh:
            declared = fh.read().strip()
    except (OSError, ValueError):
        return resources
    files = shipped_files(resources)
    try:
        key = content_digest(files)
    except OSError:
        return resources
    if key != declared:
        _warn(resources, key, f"its files do not match the digest its build declared "
              f"({DIGEST_FILE} {declared[:12]}, content {key[:12]}): the FMU was modified "
              "after its build (or built by an older msds); it runs its own files from a "
              "copy of their own, the cache of the genuine FMU is not used")
    for root in cache_roots():
        target = os.path.join(root, key)
        if os.path.isfile(os.path.join(target, DIGEST_FILE)):
            if _holds(target, files):
                mark_used(target)
                return target
            _warn(resources, f"damaged {target}", f"its cached package copy {target} is "
                  "damaged (a file changed size); copying the FMU's files again")
            _set_aside(target)
        try:
            return _make_copy(resources, files, key, root)
        except OSError:
            if os.path.isfile(os.path.join(target, DIGEST_FILE)) and _holds(target, files):
                return target  # another process won
            continue
    return resources


def share_packages(resources: str) -> None:
    """Let packages imported by another FMU find this FMU's modules too.

    Each FMU ships only the modules its unit imports (the Controller's ``fmus`` has no
    ``amb_unit``), but ``sys.modules`` is one per process: a package first imported
    from another FMU's ``resources`` would not find this FMU's submodules. This FMU's
    folder of every such package is appended to the package's ``__path__``.
    """
    for name, module in list(sys.modules.items()):  # one C call: another thread may import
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
        tree = [k for k in list(sys.modules) if k == name or k.startswith(f"{name}.")]
        files = [getattr(sys.modules.get(k), "__file__", None) for k in tree]
        if any(f is not None and not os.path.isfile(f) for f in files):
            for key in tree:
                sys.modules.pop(key, None)
            continue
        for key in tree:
            paths = getattr(sys.modules.get(key), "__path__", None)
            if isinstance(paths, list):
                paths[:] = [p for p in paths if os.path.isdir(p)]
