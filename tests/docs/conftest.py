"""The documentation's build-time generators (``docs/hooks/``), importable in the tests."""

from __future__ import annotations

import importlib
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]
HOOKS = ROOT / "docs" / "hooks"


@pytest.fixture
def hooks(monkeypatch: pytest.MonkeyPatch):
    """``hooks("file_keys")``: a module of ``docs/hooks`` (which import each other by name)."""
    monkeypatch.syspath_prepend(str(HOOKS))

    def load(name: str) -> ModuleType:
        return importlib.import_module(name)

    return load
