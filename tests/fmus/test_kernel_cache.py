"""The build's kernel steps: the compiled-kernel store is keyed by all that made them,
and a machine that cannot compile ahead of time still builds working FMUs (warned)."""

from __future__ import annotations

import json

import pytest

import fmus.build
import fmus.kernel_cache as kernel_cache
from kernels.compiled_kernel import AOT_MANIFEST


def _packages(tmp_path):
    root = tmp_path / "packages"
    (root / "rotor_fe").mkdir(parents=True)
    (root / "rotor_fe" / "a.py").write_text("x = 1\n")
    (root / "rotor_fe" / "__pycache__").mkdir()
    (root / "rotor_fe" / "__pycache__" / "a.pyc").write_bytes(b"\0")
    return root


def test_the_store_key_changes_with_any_source_and_with_the_unit(tmp_path):
    root = _packages(tmp_path)
    script = kernel_cache.Path(kernel_cache.__file__).with_name("kernel_export.py")
    key = kernel_cache._export_key(root, "AMB", script)
    assert kernel_cache._export_key(root, "AMB", script) == key
    (root / "rotor_fe" / "__pycache__" / "a.pyc").write_bytes(b"\1")  # byte code: ignored
    assert kernel_cache._export_key(root, "AMB", script) == key
    assert kernel_cache._export_key(root, "Controller", script) != key
    (root / "rotor_fe" / "a.py").write_text("x = 2\n")
    assert kernel_cache._export_key(root, "AMB", script) != key


def test_kept_kernels_are_copied_instead_of_compiled(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    root = _packages(tmp_path)
    script = kernel_cache.Path(kernel_cache.__file__).with_name("kernel_export.py")
    kept = kernel_cache.compiled_store() / kernel_cache._export_key(root, "AMB", script)
    kept.mkdir(parents=True)
    (kept / AOT_MANIFEST).write_text(json.dumps({"kernels": {"b.k": "b__k", "a.k": "a__k"}}))
    (kept / "msds_kernels.so").write_bytes(b"compiled")
    kernel_cache.write_entry_listing(kept)

    def no_compile(*args):
        raise AssertionError("compiled although kept")

    monkeypatch.setattr(kernel_cache, "_compile", no_compile)
    assert kernel_cache.export_unit_kernels(root, "AMB") == ["a.k", "b.k"]
    assert (root / "msds_kernels.so").read_bytes() == b"compiled"
    assert not (root / kernel_cache.ENTRY_LISTING).exists()


@pytest.mark.parametrize("damage", ["truncated", "edited", "extra file", "no listing"])
def test_a_damaged_kept_entry_is_compiled_again_and_replaced(tmp_path, monkeypatch, damage):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    root = _packages(tmp_path)
    script = kernel_cache.Path(kernel_cache.__file__).with_name("kernel_export.py")
    kept = kernel_cache.compiled_store() / kernel_cache._export_key(root, "AMB", script)
    kept.mkdir(parents=True)
    (kept / AOT_MANIFEST).write_text(json.dumps({"kernels": {"old.k": "old__k"}}))
    (kept / "msds_kernels.so").write_bytes(b"compiled long ago")
    kernel_cache.write_entry_listing(kept)
    assert kernel_cache.kept_entry_intact(kept)
    if damage == "truncated":
        (kept / "msds_kernels.so").write_bytes(b"comp")
    elif damage == "edited":
        (kept / AOT_MANIFEST).write_text(json.dumps({"kernels": {"evil.k": "evil__k"}}))
    elif damage == "extra file":
        (kept / "msds_kernels.py").write_text("print('hello')\n")
    else:
        (kept / kernel_cache.ENTRY_LISTING).unlink()
    assert not kernel_cache.kept_entry_intact(kept)

    def compiles(packages, name, script, timeout_s):
        (packages / AOT_MANIFEST).write_text(json.dumps({"kernels": {"new.k": "new__k"}}))
        (packages / "msds_kernels.so").write_bytes(b"compiled now")

    monkeypatch.setattr(kernel_cache, "_compile", compiles)
    assert kernel_cache.export_unit_kernels(root, "AMB") == ["new.k"]
    assert (root / "msds_kernels.so").read_bytes() == b"compiled now"
    assert not (root / "msds_kernels.py").exists()
    assert kernel_cache.kept_entry_intact(kept)  # replaced by the new compilation
    assert (kept / "msds_kernels.so").read_bytes() == b"compiled now"
    assert sorted(p.name for p in kept.parent.iterdir()) == [kept.name]


def test_a_failed_compilation_warns_and_the_build_goes_on(tmp_path, monkeypatch):
    def fails(packages, name, timeout_s=600.0):
        raise kernel_cache.KernelExportError("compiling the AMB kernels failed: no cc")

    monkeypatch.setattr(fmus.build, "export_unit_kernels", fails)
    with pytest.warns(UserWarning, match="AMB FMU will compile its kernels with numba"):
        fmus.build._export_kernels(tmp_path, "AMB")
    assert not (tmp_path / AOT_MANIFEST).exists()
