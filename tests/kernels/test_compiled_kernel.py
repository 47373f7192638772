"""The kernel switch: numba's dispatcher in a source tree, the compiled twin in an FMU.

The ahead-of-time compilation itself is tested in ``tests/fmus/test_kernel_export.py``
(it needs the build); here the switch is tested on hand-made packages and manifests.
"""

from __future__ import annotations

import importlib
import json
import sys
import sysconfig
import textwrap

import numpy as np
import pytest
from numba import njit
from numba.core.registry import CPUDispatcher
from numpy.testing import assert_allclose

from kernels.compiled_kernel import AOT_MANIFEST, Kernel, export_name, kernel, source_sha256


def _source(x: float) -> float:
    return 2.0 * x + 1.0


def test_in_a_source_tree_a_kernel_is_numbas_cached_dispatcher():
    from rotor_fe.newmark_lu import factor_operator
    from rotor_fe.step_kernel import advance_step

    for k in (factor_operator, advance_step):
        assert isinstance(k, CPUDispatcher)
        assert k._cache.__class__.__name__ == "FunctionCache"  # cache=True


def test_export_names_are_c_identifiers():
    assert export_name("amb_nmcm.circuit_tangent.bearing_outputs") == \
        "amb_nmcm__circuit_tangent__bearing_outputs"


def test_a_kernel_calls_its_twin_and_numba_compiles_its_source():
    """The twin serves Python calls; a jitted caller compiles the source instead (here
    they differ on purpose, to tell which one ran)."""
    k = Kernel(_source, twin=lambda x: -1.0)
    assert k.compiled
    assert k(3.0) == -1.0

    @njit
    def caller(x):
        return k(x) + 0.5

    assert caller(3.0) == 7.5


def test_a_kernel_without_twin_is_compiled_by_numba_at_its_first_call():
    k = Kernel(_source, twin=None)
    assert not k.compiled
    assert k(3.0) == 7.0
    assert isinstance(k.dispatcher(), CPUDispatcher)
    assert k.dispatcher().signatures  # compiled once, for float64


def _packages(tmp_path, name: str, manifest: dict | None) -> str:
    """A package ``name`` with one kernel, and a manifest at its root (or none)."""
    root = tmp_path / "root"
    (root / name).mkdir(parents=True)
    (root / name / "__init__.py").write_text("")
    (root / name / "k.py").write_text(textwrap.dedent("""
        from kernels.compiled_kernel import kernel

        @kernel
        def double(x):
            return 2.0 * x
    """))
    if manifest is not None:
        sources = {f"{name}/{f}": source_sha256(root / name / f) for f in ("__init__.py", "k.py")}
        (root / AOT_MANIFEST).write_text(json.dumps({"sources": sources, **manifest}))
    return str(root)


def _import(monkeypatch, root: str, name: str):
    monkeypatch.syspath_prepend(root)
    try:
        return importlib.import_module(f"{name}.k")
    finally:
        for module in [m for m in sys.modules if m.split(".")[0] == name]:
            del sys.modules[module]


def test_packages_without_a_manifest_get_dispatchers(tmp_path, monkeypatch):
    module = _import(monkeypatch, _packages(tmp_path, "ck_plain", None), "ck_plain")
    assert isinstance(module.double, CPUDispatcher)
    assert module.double(2.0) == 4.0


def test_a_changed_source_falls_back_to_numba_with_a_warning(tmp_path, monkeypatch):
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    root = _packages(tmp_path, "ck_stale", {"module_file": f"msds_kernels{suffix}",
                                            "kernels": {"ck_stale.k.double": "x"}})
    with open(f"{root}/ck_stale/k.py", "a") as fh:
        fh.write("# edited after the build\n")
    with pytest.warns(UserWarning, match=r"ck_stale/k.py changed since"):
        module = _import(monkeypatch, root, "ck_stale")
    assert isinstance(module.double, CPUDispatcher)
    assert_allclose(module.double(np.float64(1.5)), 3.0, rtol=0)


def test_a_missing_or_foreign_extension_falls_back_to_numba(tmp_path, monkeypatch):
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    root = _packages(tmp_path, "ck_gone", {"module_file": f"msds_kernels{suffix}",
                                           "kernels": {}})
    with pytest.warns(UserWarning, match="compiled kernels not loaded"):
        assert isinstance(_import(monkeypatch, root, "ck_gone").double, CPUDispatcher)
    other = _packages(tmp_path / "b", "ck_foreign", {"module_file": "msds_kernels.pyd",
                                                     "kernels": {}})
    assert isinstance(_import(monkeypatch, other, "ck_foreign").double, CPUDispatcher)


def test_the_decorator_is_the_dispatcher_or_a_kernel():
    assert isinstance(kernel(_source), CPUDispatcher)  # this test module: a source tree
