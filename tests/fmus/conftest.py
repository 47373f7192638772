"""Fixtures of the FMU tests: the three FMUs, built once per session into a temporary folder;
the project's C host for linux64 and win64 (:mod:`tests.fmus.c_host.hosts`).

No ``__init__.py`` in this folder: as a package it would be named ``fmus`` and shadow
the project's package.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from fmus.build import build_fmus
from fmus.standalone.build import build_standalone_fmus
from tests.fmus.c_host.hosts import CHost, HostUnavailableError, make_host


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory) -> dict[str, Path]:
    """FMU path by model identifier (DualRotor, AMB, Controller), freshly built."""
    dest = tmp_path_factory.mktemp("fmus")
    started = time.perf_counter()
    paths = build_fmus(dest, force=True)
    print(f"\nbuilt {len(paths)} FMUs in {time.perf_counter() - started:.2f} s")
    return paths


@pytest.fixture(scope="session")
def standalone_fmus(tmp_path_factory) -> dict[str, Path]:
    """The standalone FMUs (no Python inside) by model identifier, freshly built."""
    dest = tmp_path_factory.mktemp("fmus_standalone")
    started = time.perf_counter()
    paths = build_standalone_fmus(dest, force=True)
    print(f"\nbuilt {len(paths)} standalone FMUs in {time.perf_counter() - started:.2f} s")
    return paths


@pytest.fixture
def fmu_logger():
    """A logger callback for fmpy and the messages it received: (status, text)."""
    messages: list[tuple[int, str]] = []

    def logger(component, instance, status, category, message) -> None:
        messages.append((int(status), message.decode("utf-8", "replace")))

    return logger, messages


def _host(platform: str, tmp_path_factory) -> CHost:
    try:
        host = make_host(platform, tmp_path_factory.getbasetemp() / "c_hosts")
    except HostUnavailableError as exc:
        pytest.skip(str(exc))
    if host.setup_s:
        print(f"\n{platform} C host: set-up {host.setup_s:.2f} s")
    return host


@pytest.fixture(scope="session")
def linux64_host(tmp_path_factory) -> CHost:
    """The C host built with gcc; skips with one line when gcc is missing."""
    return _host("linux64", tmp_path_factory)


@pytest.fixture(scope="session")
def win64_host(tmp_path_factory) -> CHost:
    """The C host built with mingw-w64, run under wine; skips with one line when mingw-w64
    or wine is missing or wineboot fails."""
    return _host("win64", tmp_path_factory)
