"""Compile the units' entry kernels to object code for each target (run by the build).

Run as a script, in a fresh process (numba must be configured before it is imported)::

    python -m fmus.standalone.kernel_objects PLAN.json OUT_DIR

``PLAN.json`` lists the entries: ``{"symbol", "kernel": "module:function", "args":
[{"dtype", "ndim"}, ...]}`` (``ndim`` 0: a scalar). For each entry a C-callable
wrapper is compiled with :func:`numba.cfunc`::

    int64_t symbol(void **args, const int64_t *dims)

``args[j]`` points at argument j's data (a scalar: one element), ``dims`` holds the
shapes of the array arguments one after the other. The wrapper views the buffers as
arrays (:func:`numba.carray`, C order) and calls the kernel, so the machine code is
the kernel's own, compiled by numba from its one Python source (returning its status,
or 0 for a kernel that returns nothing). The LLVM modules of all wrappers are linked
into one and written as an object file per target triple with llvmlite (linux64:
``x86_64-unknown-linux-gnu``, win64: ``x86_64-pc-windows-gnu``), for the generic
x86-64 CPU. The few runtime functions numba's code may call (its error path, the
reference counts of arrays it never allocates here) are renamed ``msds_rt_*``; the
C layer of the standalone FMUs defines them (``c/numba_runtime.c``), so the objects
need no Python. So are ``hypot``, ``exp``, ``log`` and ``pow``, which the C layer binds
on Linux to glibc's first version of each: the same functions, and the FMU runs on
glibcs older than the builder's. ``OUT_DIR/kernels.json`` records the objects, the runtime symbols
each needs and numba's version.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import sys
import tempfile
from pathlib import Path

__all__ = ["TARGETS", "compile_plan", "main", "wrapper_source"]

#: Platform folder of the FMI standard -> LLVM target triple.
TARGETS = {"linux64": "x86_64-unknown-linux-gnu", "win64": "x86_64-pc-windows-gnu"}
#: Symbols of numba's runtime and of the Python C API its code may reference.
_RUNTIME = re.compile(r'@"?((?:Py|_Py|numba_|NRT_)\w*|hypot)"?(?=[\s(,)*])')
#: libm functions numba's code reaches through LLVM intrinsics, renamed for the C layer to
#: bind them to glibc's oldest version of each (``c/numba_runtime.c``).
_LIBM = re.compile(r"@llvm\.(exp|log|pow)\.f64\b")
_DTYPES = {"float64": "np.float64", "int64": "np.int64", "intp": "np.intp", "bool": "np.bool_"}


def wrapper_source(function: str, args: list[dict[str, object]]) -> str:
    """Python source of the cfunc wrapper of ``function`` for the argument types ``args``."""
    lines = ["def wrapper(args, dims):"]
    names, at = [], 0
    for j, arg in enumerate(args):
        dtype, ndim = _DTYPES[str(arg["dtype"])], int(arg["ndim"])
        if ndim == 0:
            lines.append(f"    a{j} = carray(args[{j}], (1,), {dtype})[0]")
        else:
            shape = ", ".join(f"dims[{at + d}]" for d in range(ndim))
            lines.append(f"    a{j} = carray(args[{j}], ({shape},), {dtype})")
            at += ndim
        names.append(f"a{j}")
    lines.append(f"    status = {function}({', '.join(names)})")
    lines.append("    return 0 if status is None else status")
    return "\n".join(lines) + "\n"


def _compile_entry(entry: dict[str, object]) -> tuple[str, str]:
    """(LLVM IR, native name) of one entry's wrapper."""
    import numpy as np
    from numba import carray, cfunc, types

    module_name, _, function = str(entry["kernel"]).partition(":")
    kernel = getattr(importlib.import_module(module_name), function)
    namespace = {"carray": carray, "np": np, function: kernel}
    exec(wrapper_source(function, list(entry["args"])), namespace)  # noqa: S102
    signature = types.int64(types.CPointer(types.voidptr), types.CPointer(types.int64))
    compiled = cfunc(signature, error_model="numpy")(namespace["wrapper"])
    return compiled.inspect_llvm(), compiled.native_name


def compile_plan(plan: list[dict[str, object]], out_dir: Path) -> dict[str, object]:
    """Compile every entry of ``plan``; write one object per target into ``out_dir``."""
    import llvmlite.binding as llvm
    import numba

    llvm.initialize_all_targets()
    llvm.initialize_all_asmprinters()
    merged = None
    for entry in plan:
        ir, native = _compile_entry(entry)
        ir = ir.replace(f'@"{native}"', f"@{entry['symbol']}").replace(
            f"@{native}", f"@{entry['symbol']}")
        ir = _RUNTIME.sub(lambda m: f"@msds_rt_{m.group(1)}", ir)
        ir = _LIBM.sub(lambda m: f"@msds_rt_{m.group(1)}", ir)
        module = llvm.parse_assembly(ir)
        if merged is None:
            merged = module
        else:
            merged.link_in(module)
    assert merged is not None
    text = str(merged)
    runtime = sorted(set(re.findall(r"@\"?(msds_rt_\w+)\"?", text)))
    objects = {}
    for platform, triple in TARGETS.items():
        module = llvm.parse_assembly(text)
        machine = llvm.Target.from_triple(triple).create_target_machine(
            cpu="x86-64", features="", opt=3, reloc="pic", codemodel="default")
        module.triple = triple
        module.data_layout = str(machine.target_data)
        module.verify()
        path = out_dir / f"kernels_{platform}.o"
        path.write_bytes(machine.emit_object(module))
        objects[platform] = path.name
    record = {"objects": objects, "runtime_symbols": runtime,
              "entries": [e["symbol"] for e in plan], "numba": numba.__version__,
              "llvmlite": llvm.llvm_version_info and ".".join(map(str, llvm.llvm_version_info))}
    (out_dir / "kernels.json").write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    return record


def main(argv: list[str]) -> None:
    plan_path, out_dir = Path(argv[0]), Path(argv[1])
    plan = json.loads(plan_path.read_text(encoding="utf-8"))
    compile_plan(plan, out_dir)


if __name__ == "__main__":
    # numba compiles for the generic CPU (the FMU runs on other machines) from the
    # sources (a fresh cache, removed after: a cached kernel has no LLVM IR to link)
    os.environ["NUMBA_CPU_NAME"] = "generic"
    os.environ["NUMBA_CPU_FEATURES"] = ""
    with tempfile.TemporaryDirectory(prefix="msds_numba_cache_") as cache:
        os.environ["NUMBA_CACHE_DIR"] = cache
        main(sys.argv[1:])
