"""Ahead-of-time compiled kernels (``numba.pycc``): exported, loaded without numba,
equal to numba's just-in-time code to the bit.

One small package is compiled (about 15 s): its kernel calls another kernel and
computes a sum whose rounding depends on the order of the operations.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from kernels.compiled_kernel import AOT_MANIFEST

REPO = Path(__file__).resolve().parents[2]

_KERNELS = textwrap.dedent("""
    import math

    import numpy as np

    from kernels.compiled_kernel import kernel


    @kernel
    def _term(x, k):
        return math.sin(x * k) / (1.0 + k * k)


    @kernel
    def fourier_sum(x, out):
        for i in range(x.shape[0]):
            s = 0.0
            for k in range(1, 40):
                s += _term(x[i], float(k))
            out[i] = s
        return out.sum()


    @kernel
    def never_called(x):
        return x + 1.0
""")

#: Run in a fresh process with the package's root first on sys.path.
_EXPORT = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    root = Path(sys.argv[1])
    sys.path.insert(0, str(root))
    import numpy as np
    from aot_probe.kernels import fourier_sum
    x = np.linspace(0.0, 3.0, 7)
    out = np.empty(7)
    total = fourier_sum(x, out)
    from fmus.kernel_export import called_kernels, export_kernels
    manifest = export_kernels(root, *called_kernels(root))
    print(json.dumps({"total": total, "out": out.tolist(), "kernels": manifest["kernels"]}))
""")

_LOAD = textwrap.dedent("""
    import json, sys, warnings
    sys.path.insert(0, sys.argv[1])
    warnings.simplefilter("error")
    import numpy as np
    from aot_probe import kernels
    x = np.linspace(0.0, 3.0, 7)
    out = np.empty(7)
    total = kernels.fourier_sum(x, out)
    report = {"total": total, "out": out.tolist(), "numba": "numba" in sys.modules,
              "type": type(kernels.fourier_sum).__name__,
              "compiled": getattr(kernels.fourier_sum, "compiled", False),
              "never_called_compiled": getattr(kernels.never_called, "compiled", False)}
    report["never_called"] = kernels.never_called(1.5)  # numba compiles it now
    report["numba_after"] = "numba" in sys.modules
    print(json.dumps(report))
""")


def _python(script: str, root: Path) -> dict:
    done = subprocess.run([sys.executable, "-B", "-c", script, str(root)], cwd=REPO,
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("aot") / "packages"
    (root / "aot_probe").mkdir(parents=True)
    (root / "aot_probe" / "__init__.py").write_text("")
    (root / "aot_probe" / "kernels.py").write_text(_KERNELS)
    return root, _python(_EXPORT, root)


def test_the_called_kernels_are_exported_with_their_callees(exported):
    root, jit = exported
    assert sorted(jit["kernels"]) == ["aot_probe.kernels._term", "aot_probe.kernels.fourier_sum"]
    manifest = json.loads((root / AOT_MANIFEST).read_text())
    assert (root / manifest["module_file"]).is_file()
    assert sorted(manifest["sources"]) == ["aot_probe/__init__.py", "aot_probe/kernels.py"]


def test_the_compiled_twin_loads_without_numba_and_equals_the_jit_to_the_bit(exported):
    root, jit = exported
    aot = _python(_LOAD, root)
    assert aot["numba"] is False
    assert (aot["type"], aot["compiled"]) == ("Kernel", True)
    assert aot["total"] == jit["total"]
    assert aot["out"] == jit["out"]
    # a kernel the build never called is compiled by numba at its first call
    assert aot["never_called_compiled"] is False
    assert aot["never_called"] == 2.5
    assert aot["numba_after"] is True


def test_an_edited_source_is_not_served_by_the_stale_twin(exported, tmp_path):
    root, jit = exported
    import shutil

    copy = tmp_path / "packages"
    shutil.copytree(root, copy, ignore=shutil.ignore_patterns("__pycache__"))
    kernels = copy / "aot_probe" / "kernels.py"
    kernels.write_text(kernels.read_text().replace("1.0 + k * k", "2.0 + k * k"))
    script = _LOAD.replace('warnings.simplefilter("error")', 'warnings.simplefilter("ignore")')
    edited = _python(script, copy)
    assert edited["type"] == "CPUDispatcher"  # the whole package falls back to numba
    assert edited["numba"] is True
    assert edited["total"] != jit["total"]  # the edit is what runs
