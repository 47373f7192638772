"""Remove what the FMUs' caches hold and no FMU has used for a while.

Two caches grow with every build of changed sources, by one entry per content:

* the stable package copies (:func:`fmus.fmu_bootstrap.stable_packages`, one folder per
  FMU content, about 1 MB with its compiled kernels), stamped at every FMU start
  (:func:`fmus.fmu_bootstrap.mark_used`);
* the compiled-kernel store (:func:`fmus.kernel_cache.compiled_store`, one folder per
  compiled unit), stamped when a build reuses an entry.

An entry's stamp file (the copy's digest file, the store entry's manifest) has the
time of its last use. :func:`prune_caches`, run by :func:`fmus.build.build_fmus` after
each build, removes the entries unused for ``max_age_days`` and the partial folders an
interrupted copy left behind (older than a day). Nothing is lost: an FMU whose copy was
removed makes it again from its own files at its next start, and a build compiles again
what the store no longer holds. Only folders named as the caches name them (a SHA-256
in hex, optionally ``.<pid>.part``) are ever removed.
"""

from __future__ import annotations

import re
import shutil
import time
from pathlib import Path

from fmus.fmu_bootstrap import DIGEST_FILE, cache_roots
from fmus.kernel_cache import compiled_store
from kernels.compiled_kernel import AOT_MANIFEST

__all__ = ["PARTIAL_AGE_S", "prune_caches"]

#: Age (s) after which a partial folder is an interrupted copy's, not one in progress.
PARTIAL_AGE_S = 86400.0
_ENTRY = re.compile(r"[0-9a-f]{64}")
_PARTIAL = re.compile(r"[0-9a-f]{64}\.\d+\.part")


def _stale(folder: Path, stamp: str, oldest_s: float, now_s: float) -> bool:
    if _PARTIAL.fullmatch(folder.name):
        return folder.stat().st_mtime < now_s - PARTIAL_AGE_S
    if not _ENTRY.fullmatch(folder.name):
        return False
    marker = folder / stamp
    return (marker.stat().st_mtime if marker.is_file() else folder.stat().st_mtime) < oldest_s


def prune_caches(max_age_days: float = 30.0, now_s: float | None = None) -> list[Path]:
    """Remove cache entries unused for ``max_age_days`` (days); the folders removed.

    Parameters
    ----------
    max_age_days : float
        Age of the last use (days) beyond which an entry goes; > 0.
    now_s : float, optional
        The present (s since the epoch); default the clock's.
    """
    if not max_age_days > 0.0:
        raise ValueError(f"max_age_days must be > 0, got {max_age_days!r}")
    now_s = time.time() if now_s is None else now_s
    oldest_s = now_s - max_age_days * 86400.0
    removed = []
    caches = [(Path(root), DIGEST_FILE) for root in cache_roots()]
    caches.append((compiled_store(), AOT_MANIFEST))
    for root, stamp in caches:
        if not root.is_dir():
            continue
        for folder in sorted(root.iterdir()):
            try:
                if folder.is_dir() and _stale(folder, stamp, oldest_s, now_s):
                    shutil.rmtree(folder)
                    removed.append(folder)
            except OSError:
                continue  # in use elsewhere, or removed meanwhile: left alone
    return removed
