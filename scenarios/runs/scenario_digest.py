"""What a result of a scenario file depends on, as one digest."""

from __future__ import annotations

import hashlib
from pathlib import Path

from scenarios.runs.scenario_file import load_scenario

__all__ = ["scenario_digest"]


def scenario_digest(scenario_file: str | Path) -> str:
    """SHA-256 (hex, 16 digits) of what a point's result depends on besides its
    overrides: the scenario file's bytes, the model file's (and those it is based on,
    :func:`fmus.model_data.records.model_files`) and the system file's, and the units'
    sources (:func:`fmus.build.source_digest`, which the FMUs are built from).
    A point whose digest changed is a new point (:class:`~scenarios.sweeps.executors.PointStore`).
    """
    from fmus.build import source_digest
    from fmus.model_data.records import model_files
    from scenarios.cosim.system.description import DEFAULT_SYSTEM_FILE

    path = Path(scenario_file).resolve()
    scenario = load_scenario(path)
    digest = hashlib.sha256()
    for part in (path, *model_files(scenario.model_path()),
                 scenario.system_path() or DEFAULT_SYSTEM_FILE):
        data = Path(part).read_bytes()
        digest.update(f"{len(data)}\0".encode() + data)
    digest.update(source_digest().encode())
    return digest.hexdigest()[:16]
