"""The FEM-calibrated model file: a variant of the reference model with two fitted values.

``msds fem compare --write-model FILE`` writes FILE as::

    # (header: what it is, how it was made, the command, its k_i, k_s and curve errors)
    base = "<the reference model, relative to FILE's folder>"

    [amb.geometry]
    fringe_extent_m = ...
    rotor_magnetic_thickness_m = ...

i.e. only the values of :data:`~amb_nmcm.fem.calibration.FITTED_FIELDS` that the full
NMCM's fit (:func:`~amb_nmcm.fem.calibration.fit_nmcm`, ``plane=False``) gives; every
other value comes from the reference model (:data:`BASE_KEY` of
:mod:`fmus.model_data.records`), so the file follows every later change of it. The
header's numbers are those of the law a scenario naming FILE runs
(:func:`~amb_nmcm.force_law.make_force_law` of the file's ``[amb]``), read back from
the file as written (values rounded to 6 significant digits).

The file is written under a temporary name next to FILE, read back, and renamed into
place: a FILE that cannot be written is refused in one line and an existing FILE stays
as it was.
"""

from __future__ import annotations

import json
import os
import uuid
from dataclasses import replace
from pathlib import Path

import numpy as np

from amb_nmcm.fem.calibration import FITTED_FIELDS, compare_with_fem
from amb_nmcm.fem.force_table import FEMForceTable
from amb_nmcm.force_law import make_force_law
from amb_nmcm.parameters import AMBParameters
from fmus.model_data.amb_section import load_amb
from fmus.model_data.records import BASE_KEY, DEFAULT_MODEL_FILE
from scenarios.runs.results_manifest import check_writable

__all__ = ["WRITTEN_BY", "base_reference", "check_model_target", "model_file_text",
           "write_calibrated_model"]

_OPTION = "--write-model"


#: The line a model file written by ``--write-model`` holds (an existing file without it
#: is the user's and is not overwritten).
WRITTEN_BY = f"# Written by: msds fem compare {_OPTION} <this file>"


def check_model_target(path: Path | str) -> Path:
    """``path`` if a model file can be written there, else one :class:`ValueError` line.

    Refused: a folder, or a name ending in a path separator (a folder meant); a file in
    a folder that does not exist, or is a file; the reference model itself (the file is
    based on it); an existing file msds did not write (no :data:`WRITTEN_BY` line); a
    file or folder that cannot be written (tried with a probe file, so a read-only
    file system is refused before the comparison runs, for root too).
    """
    text = str(path)
    path = Path(path)
    if path.is_dir() or text.endswith(("/", os.sep)):
        raise ValueError(f"{_OPTION} {text}: is a folder; give the .toml model file to write")
    if not path.parent.is_dir():
        why = (f"{path.parent} is a file, not a folder" if path.parent.exists()
               else f"folder {path.parent} does not exist")
        raise ValueError(f"{_OPTION} {path}: cannot be written: {why}")
    if path.resolve() == DEFAULT_MODEL_FILE.resolve():
        raise ValueError(f"{_OPTION} {path}: is the reference model the calibrated file is "
                         "based on; give another file")
    if path.exists():
        try:
            ours = WRITTEN_BY in path.read_text(encoding="utf-8", errors="replace")
        except OSError as exc:
            raise ValueError(f"{_OPTION} {path}: cannot be read: {exc.strerror or exc}") \
                from None
        if not ours:
            raise ValueError(f"{_OPTION} {path}: is a file msds did not write (no "
                             f"'{WRITTEN_BY}' line); nothing was touched; give a new file")
        if not os.access(path, os.W_OK):
            raise ValueError(f"{_OPTION} {path}: cannot be written: the file is read-only")
    check_writable(path.parent, _OPTION, named=path)
    return path


def base_reference(path: Path) -> str:
    """The reference model's path as ``base`` of a model file at ``path``: relative to
    its folder (``/`` separated), or absolute if it is on another drive."""
    target = DEFAULT_MODEL_FILE.resolve()
    try:
        rel = os.path.relpath(target, Path(path).resolve().parent)
    except ValueError:  # another drive (Windows)
        return target.as_posix()
    return Path(rel).as_posix()


def _percent(value: float, reference: float) -> str:
    return f"{100.0 * (value / reference - 1.0):+.1f} %"


def model_file_text(fitted: dict[str, float], reference: AMBParameters, table: FEMForceTable,
                    base: str) -> str:
    """The model file of the module docstring.

    The header's numbers are those of ``reference`` with the values as written (6
    significant digits), as a scenario naming the file runs it.

    Parameters
    ----------
    fitted : dict
        Value (m) per field of :data:`~amb_nmcm.fem.calibration.FITTED_FIELDS`.
    reference : AMBParameters
        The reference model's bearing (the fit's start, the default NMCM).
    table : FEMForceTable
        The FEM table fitted to.
    base : str
        The ``base`` entry (:func:`base_reference`).
    """
    written = {name: f"{fitted[name]:.6g}" for name in FITTED_FIELDS}
    geo = replace(reference.geometry, **{k: float(v) for k, v in written.items()})
    cal = compare_with_fem(make_force_law(replace(reference, geometry=geo)), table)
    default = compare_with_fem(make_force_law(reference), table)
    fem_ki, fem_ks = table.centre_k_i_n_a, table.centre_k_s_n_m
    with_k_s = bool(np.isfinite(fem_ks))
    e0, e20 = (100.0 * v for v in cal.max_error_fraction)
    d0, d20 = (100.0 * v for v in default.max_error_fraction)
    start = ", ".join(f"{1e3 * getattr(reference.geometry, f):.3g} mm" for f in FITTED_FIELDS)
    mesh = ", ".join(f"{k} {v:g}" for k, v in table.resolution.items())
    header = [
        "# The reference MSDS with the NMCM's two judged [amb.geometry] values fitted to the",
        "# 2-D FEM of the bearing. A variant of the reference model (base below): it holds",
        "# only the two fitted values and follows the reference model in everything else.",
        "#",
        "# Fitted: fringe_extent_m and rotor_magnetic_thickness_m of the full NMCM (3-D terms",
        "# on: the law a scenario naming this file runs), by scipy least_squares (bounded TRF,",
        f"# start {start}) on f_x of the cached 2-D FEM force table at e = 0 and 20 %,",
        "# i = -3 ... 3 A, each curve scaled by its largest |f_FEM|"
        + (", plus the relative k_s" if with_k_s else "."),
        *(["# error at the centre."] if with_k_s else []),
        f"# FEM table: amb_nmcm/fem/force_table.json (NGSolve {table.ngsolve_version};",
        f"# mesh {mesh}).",
        f"{WRITTEN_BY}; run it again after a change",
        "# of the reference model's [amb]. docs/guide/fem-check.md.",
        "#",
    ]
    if with_k_s:
        header += [
            f"# Against the FEM (k_i {fem_ki:.2f} N/A, k_s {fem_ks / 1e3:.1f} kN/m at the centre):",
            f"# k_i {cal.k_i_n_a:.2f} N/A ({_percent(cal.k_i_n_a, fem_ki)}), "
            f"k_s {cal.k_s_n_m / 1e3:.1f} kN/m ({_percent(cal.k_s_n_m, fem_ks)});"]
    else:
        header += [f"# At the centre: k_i {cal.k_i_n_a:.2f} N/A, "
                   f"k_s {cal.k_s_n_m / 1e3:.1f} kN/m (the table has no FEM k_s);"]
    header += [
        f"# largest force error {e0:.1f} % at e = 0, {e20:.1f} % at e = 20 % (of the curve's",
        f"# largest |f_FEM|; the reference model's NMCM: {d0:.1f} %, {d20:.1f} %).",
    ]
    body = [f"{BASE_KEY} = {json.dumps(base, ensure_ascii=False)}", "", "[amb.geometry]"]
    for name in FITTED_FIELDS:
        line = f"{name} = {written[name]}"
        ref = getattr(reference.geometry, name)
        body.append(f"{line:<40} # reference {ref:g}")
    return "\n".join(header + body) + "\n"


def write_calibrated_model(fitted: dict[str, float], reference: AMBParameters,
                           table: FEMForceTable, path: Path) -> Path:
    """Write the calibrated model file at ``path`` (module docstring).

    Raises
    ------
    ValueError
        ``path`` cannot be written (:func:`check_model_target`), or the file written does
        not read back as the reference bearing with the fitted values; one line, and an
        existing file at ``path`` is left as it was.
    """
    path = check_model_target(Path(path))
    text = model_file_text(fitted, reference, table, base_reference(path))
    partial = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    try:
        try:
            partial.write_text(text, encoding="utf-8")
        except OSError as exc:
            raise ValueError(f"{_OPTION} {path}: cannot be written: "
                             f"{exc.strerror or exc}") from None
        back = load_amb(partial).geometry
        for name in FITTED_FIELDS:
            if abs(getattr(back, name) / fitted[name] - 1.0) > 1e-5:
                raise ValueError(f"{_OPTION} {path}: {name} reads back as "
                                 f"{getattr(back, name)!r}, expected {fitted[name]!r}")
        try:
            os.replace(partial, path)
        except OSError as exc:
            raise ValueError(f"{_OPTION} {path}: cannot be written: "
                             f"{exc.strerror or exc}") from None
    finally:
        partial.unlink(missing_ok=True)
    return path
