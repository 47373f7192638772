"""A built FMU truncated or edited since its build is built again, with one line naming
it, not reused (issue 22, L03)."""

from __future__ import annotations

import json

import fmus.build
from fmus.build import EXAMPLE_FMU, SIGNALS_FMU, build_fmus, fmu_paths
from fmus.built_files import changed_files, file_digests


def test_changed_files_are_the_missing_truncated_and_edited_ones(tmp_path):
    paths = [tmp_path / f"{n}.fmu" for n in "abcd"]
    for path in paths:
        path.write_bytes(b"PK" + path.name.encode() * 1000)
    recorded = file_digests(paths)
    assert sorted(recorded) == ["a.fmu", "b.fmu", "c.fmu", "d.fmu"]
    assert changed_files(recorded, paths) == []
    paths[0].write_bytes(paths[0].read_bytes()[:100])  # truncated
    paths[1].write_bytes(paths[1].read_bytes().replace(b"b", b"x", 1))  # edited, same size
    paths[2].unlink()
    assert changed_files(recorded, paths) == paths[:3]
    assert changed_files(None, paths) == paths  # nothing recorded (an older build)


def test_a_truncated_built_fmu_is_built_again_with_one_line(tmp_path, monkeypatch, capsys):
    dest = tmp_path / "fmus"
    builds = []

    def fake_build_all(root, dest):
        builds.append(dest)
        dest.mkdir(parents=True, exist_ok=True)
        for path in [*fmu_paths(dest).values(), dest / EXAMPLE_FMU, dest / SIGNALS_FMU]:
            path.write_bytes(b"PK\x03\x04 a complete FMU " * 100)
        return fmu_paths(dest), fmus.build.source_digest()

    monkeypatch.setattr(fmus.build, "_build_all", fake_build_all)
    monkeypatch.setattr(fmus.build, "prune_caches", lambda: [])
    paths = build_fmus(dest)
    assert len(builds) == 1
    assert sorted(json.loads((dest / "manifest.json").read_text())["files"]) == sorted(
        ["AMB.fmu", "Controller.fmu", "DualRotor.fmu", EXAMPLE_FMU, SIGNALS_FMU])
    build_fmus(dest)
    assert len(builds) == 1 and capsys.readouterr().err == ""  # up to date: reused
    data = paths["Controller"].read_bytes()
    paths["Controller"].write_bytes(data[: len(data) // 2])
    build_fmus(dest)
    assert len(builds) == 2
    assert capsys.readouterr().err.splitlines() == [
        f"msds: warning: {paths['Controller']} is not the FMU the build wrote (damaged, "
        "truncated or edited since): building the FMUs again"]
    assert paths["Controller"].read_bytes() == data
