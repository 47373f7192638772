"""Compile one unit's kernels ahead of time into its FMU's packages (run by the build).

Run as a script, in a fresh process, on the staged packages of one FMU::

    python kernel_export.py PACKAGES_ROOT UNIT VARIANTS_JSON

``UNIT`` is ``module:Class`` (e.g. ``fmus.amb_unit:AMBUnit``), ``VARIANTS_JSON`` a
list of start-value tables (port name -> value). The script imports the unit from
``PACKAGES_ROOT`` (never from the repository), runs it a few steps in every variant
with numba compiling as usual, then exports every kernel that was called from Python
with the one signature it was called with: ``numba.pycc`` compiles them, and all they
call, into ``PACKAGES_ROOT/msds_kernels<suffix>``, a CPython extension that needs
neither numba nor a compiler at run time. ``msds_kernels.json`` lists the module file,
the kernels and the SHA-256 of every module of the packages
(:mod:`kernels.compiled_kernel` reads it). The code is compiled for the generic CPU of
the platform (the FMU may run on another machine than the one that built it) and with
numba's default flags, so it computes what the just-in-time kernels compute.
"""

from __future__ import annotations

import importlib
import json
import sys
import warnings
from pathlib import Path

__all__ = ["called_kernels", "export_kernels", "main", "run_variants"]


def run_variants(unit_spec: str, variants: list[dict[str, object]], root: Path,
                 steps: int = 3, step_s: float = 1e-4) -> None:
    """Initialise the unit ``module:Class`` in each variant and step it ``steps`` times."""
    module_name, _, class_name = unit_spec.partition(":")
    unit_class = getattr(importlib.import_module(module_name), class_name)
    for start in variants:
        unit = unit_class()
        for name, value in start.items():
            unit.set(name, value)
        unit.initialise(0.0, str(root))
        for k in range(steps):
            unit.do_step(k * step_s, step_s)


def called_kernels(root: Path) -> tuple[dict[str, object], list[str]]:
    """Dispatchers of the modules imported from ``root`` that were compiled, by qualified
    name, with one signature; and the names of those compiled with several.

    A dispatcher records the signatures of calls from Python and from other kernels
    alike. One with several signatures is an inner function (the kernels called from
    the units' Python code take one set of array types): it is compiled into its
    callers, not exported.
    """
    from numba.core.registry import CPUDispatcher

    found, inner = {}, []
    for name, module in sorted(sys.modules.items()):
        file = getattr(module, "__file__", None)
        if not file or not Path(file).resolve().is_relative_to(root):
            continue
        for value in vars(module).values():
            if (isinstance(value, CPUDispatcher) and value.py_func.__module__ == name
                    and value.signatures):
                qualified = f"{name}.{value.py_func.__qualname__}"
                if len(value.signatures) == 1:
                    found[qualified] = value
                else:
                    inner.append(qualified)
    return found, sorted(inner)


def export_kernels(root: Path, kernels: dict[str, object], inner: list[str]
                   ) -> dict[str, object]:
    """Compile ``kernels`` into ``root``; write and return the manifest (``inner``:
    the kernels compiled only into others, recorded)."""
    import numba
    from numba.core.errors import NumbaPendingDeprecationWarning

    from kernels.compiled_kernel import AOT_MANIFEST, AOT_MODULE, export_name, source_sha256

    with warnings.catch_warnings():
        # numba.pycc is deprecated without a replacement yet; it works in numba 0.59-0.68
        warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
        from numba.pycc import CC

        cc = CC(AOT_MODULE)
    cc.output_dir = str(root)
    cc.verbose = False
    signatures = {}
    for qualified, dispatcher in kernels.items():
        signature = dispatcher.overloads[dispatcher.signatures[0]].signature
        cc.export(export_name(qualified), signature)(dispatcher)
        signatures[qualified] = str(signature)
    cc.compile()
    # the packages' modules (the top-level bootstrap module is not copied with them)
    sources = sorted(p for p in root.glob("*/**/*.py") if "__pycache__" not in p.parts)
    manifest = {
        "module_file": cc.output_file,
        "kernels": {q: export_name(q) for q in kernels},
        "signatures": signatures,
        "not_exported": inner,
        "sources": {p.relative_to(root).as_posix(): source_sha256(p) for p in sources},
        "numba": numba.__version__,
        "target_cpu": "generic",
    }
    (root / AOT_MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return manifest


def main(argv: list[str]) -> None:
    root, unit_spec, variants = Path(argv[0]).resolve(), argv[1], json.loads(argv[2])
    sys.path.insert(0, str(root))
    import kernels  # every FMU's packages hold it: the kernels' decorator

    if not Path(kernels.__file__).resolve().is_relative_to(root):
        raise SystemExit(f"kernels imported from {kernels.__file__}, not from {root}")
    run_variants(unit_spec, variants, root)
    manifest = export_kernels(root, *called_kernels(root))
    print(json.dumps(sorted(manifest["kernels"])))


if __name__ == "__main__":
    main(sys.argv[1:])
