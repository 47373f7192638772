"""Cache pruning: entries unused for the age go, used and foreign ones stay; an FMU
start stamps its package copy as used."""

from __future__ import annotations

import os
import tempfile
import time

import pytest

from fmus.cache_pruning import prune_caches
from fmus.fmu_bootstrap import DIGEST_FILE, content_digest, shipped_files, stable_packages
from fmus.kernel_cache import compiled_store
from kernels.compiled_kernel import AOT_MANIFEST

DAY = 86400.0


@pytest.fixture
def caches(tmp_path, monkeypatch):
    """Every cache root in ``tmp_path``: $MSDS_FMU_CACHE, $XDG_CACHE_HOME, the temp dir."""
    monkeypatch.setenv("MSDS_FMU_CACHE", str(tmp_path / "fmu_cache"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    return tmp_path


def _entry(root, name, stamp, age_days, now):
    folder = root / name
    folder.mkdir(parents=True)
    (folder / stamp).write_text("x")
    (folder / "payload").write_text("y")
    for path in (folder / stamp, folder):
        os.utime(path, (now - age_days * DAY, now - age_days * DAY))
    return folder


def test_only_entries_unused_for_the_age_are_removed(caches):
    now = time.time()
    packages = caches / "fmu_cache"
    store = compiled_store()
    old_copy = _entry(packages, "a" * 64, DIGEST_FILE, 40, now)
    used_copy = _entry(packages, "b" * 64, DIGEST_FILE, 3, now)
    foreign = _entry(packages, "my-notes", DIGEST_FILE, 400, now)
    old_partial = _entry(packages, "c" * 64 + ".123.part", "-", 2, now)
    new_partial = _entry(packages, "d" * 64 + ".124.part", "-", 0.01, now)
    old_kernels = _entry(store, "e" * 64, AOT_MANIFEST, 31, now)
    new_kernels = _entry(store, "f" * 64, AOT_MANIFEST, 29, now)
    removed = prune_caches(30.0, now_s=now)
    assert sorted(removed) == sorted([old_copy, old_partial, old_kernels])
    assert not any(p.exists() for p in removed)
    assert all(p.is_dir() for p in (used_copy, foreign, new_partial, new_kernels))


def test_an_fmu_start_stamps_its_copy_as_used(caches):
    now = time.time()
    resources = caches / "resources"
    resources.mkdir()
    key = content_digest(shipped_files(str(resources)))  # no package: the empty content
    (resources / DIGEST_FILE).write_text(key + "\n")
    copy = _entry(caches / "fmu_cache", key, DIGEST_FILE, 40, now)
    (copy / "payload").unlink()
    assert stable_packages(str(resources)) == str(copy)
    assert (copy / DIGEST_FILE).stat().st_mtime > now - 60
    assert prune_caches(30.0) == []


def test_a_new_copy_is_stamped_now_not_with_the_fmus_build_time(caches):
    resources = caches / "resources"
    (resources / "fmus").mkdir(parents=True)
    (resources / "fmus" / "__init__.py").write_text("")
    key = content_digest(shipped_files(str(resources)))
    (resources / DIGEST_FILE).write_text(key + "\n")
    for path in (resources / DIGEST_FILE, resources / "fmus" / "__init__.py"):
        os.utime(path, (time.time() - 90 * DAY,) * 2)  # an old FMU
    copy = stable_packages(str(resources))
    assert copy == str(caches / "fmu_cache" / key)
    assert prune_caches(30.0) == []


def test_the_age_must_be_positive(caches):
    with pytest.raises(ValueError, match="max_age_days"):
        prune_caches(0.0)
