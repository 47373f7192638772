"""Physical plausibility of a scenario: warnings, and the one refusal of the analysis window.

A speed beyond :data:`MAX_SPEED_RAD_S`, a static load beyond what the three bearings
can carry at the current limit, or an unbalance eccentricity beyond the air gap is
legal input, but hardly what was meant; the command prints one warning line per
finding, with the number, and runs (a touchdown or a saturation is then the likely
verdict).

An analysis window too short to separate the frequencies the analysis fits (f_i, f_o
and their combinations m f_o ± n f_i at the scenario's speeds) would report
amplitudes of an ill-conditioned fit; :func:`check_analysis_window` refuses it before
the run, naming the shortest window that works
(:func:`~scenarios.analysis.steady_state.shortest_window`). A run shorter than two
windows is not refused (short smoke runs are legitimate): its steady state is judged
``NOT settled (record ... shorter than two ... windows)`` and its amplitudes are
reported only where the fit is determined
(:func:`~scenarios.analysis.run_analysis.undetermined_reason`).

The current limit lives in one place, ``controller.current_limit_a`` (the master
supervises and clamps by it, :mod:`scenarios.cosim.master.command_limit`): a
``units.controller.parameters.current_limit`` that differs from it is refused
(:func:`check_current_limit`). :func:`check_before_run` makes both checks.
"""

from __future__ import annotations

import math
from pathlib import Path

from amb_nmcm.linear_law import linear_coefficients
from fmus.model_data.model import MSDSModel
from fmus.model_data.records import ModelFileError
from scenarios.analysis.steady_state import RESOLUTION_PERIODS, shortest_window
from scenarios.runs.scenario_file import Scenario
from scenarios.runs.units_setup import controller_parameters, start_speeds

__all__ = ["MAX_SPEED_RAD_S", "check_analysis_window", "check_before_run", "check_current_limit",
           "plausibility_warnings"]

#: Largest rotor speed taken without a warning (rad/s): about 19,000 rpm, five times
#: the paper's highest speed; the FE rotor's modes and the AMB model are not meant
#: for more.
MAX_SPEED_RAD_S = 2000.0


def plausibility_warnings(scenario: Scenario, model: MSDSModel) -> list[str]:
    """One line per implausible value of ``scenario`` (empty if none)."""
    name = Path(scenario.source).name
    found = []
    wi, ratio = start_speeds(scenario, model)
    speeds = {"omega_inner_rad_s": wi, "omega_outer (omega_inner x speed_ratio)": wi * ratio}
    if scenario.operation.run_up_to_rad_s is not None:
        speeds["run_up_to_rad_s"] = scenario.operation.run_up_to_rad_s
    for field, value in speeds.items():
        if abs(value) > MAX_SPEED_RAD_S:
            found.append(f"{name}: operation.{field} = {value:g} rad/s is beyond "
                         f"{MAX_SPEED_RAD_S:g} rad/s, more than the model is meant for")
    k_i, _ = linear_coefficients(model.amb)
    limit = controller_parameters(model, scenario).current_limit_a
    capacity = 3 * k_i * limit
    if scenario.load.force_n > capacity:
        found.append(f"{name}: load.force_n = {scenario.load.force_n:g} N is beyond what the "
                     f"three bearings carry at the current limit, about {capacity:.0f} N "
                     f"(3 x k_i {k_i:.1f} N/A x {limit:g} A); expect a touchdown")
    found += _unbalance_warnings(scenario, model)
    return found


def _unbalance_warnings(scenario: Scenario, model: MSDSModel) -> list[str]:
    """A mass eccentricity beyond the air gap g0, in the model file or a rotor parameter."""
    g0 = model.amb.air_gap_m
    model_file = scenario.model_path()
    where = model_file.name if model_file is not None else "the reference model"
    values = [(where, f"rotor.unbalances[{k}].eccentricity_m ({u.disk})", u.eccentricity_m)
              for k, u in enumerate(model.rotor.unbalances)]
    rotor = scenario.units.get("rotor")
    for key in ("unbalance_inner_eccentricity", "unbalance_outer_eccentricity"):
        value = rotor.parameters.get(key) if rotor is not None else None
        if isinstance(value, int | float) and not isinstance(value, bool):
            values.append((Path(scenario.source).name, f"units.rotor.parameters.{key}",
                           float(value)))
    return [f"{file}: {field} = {value:g} m is beyond the air gap g0 = {g0 * 1e3:g} mm, "
            f"no rotor of this machine is that unbalanced; expect a touchdown"
            for file, field, value in values if abs(value) > g0]


def check_analysis_window(scenario: Scenario, model: MSDSModel) -> None:
    """Refuse an analysis window too short to separate the fitted frequencies.

    The frequencies are those the run's analysis fits at the scenario's start speeds
    (f_i, f_o and m f_o ± n f_i up to ``analysis.max_order``, below the record's
    Nyquist frequency); a window shorter than ``RESOLUTION_PERIODS`` periods of their
    closest spacing is refused.

    Raises
    ------
    ModelFileError
        One line naming the file, ``analysis.window_s`` and the shortest window that
        works (s).
    """
    wi, ratio = start_speeds(scenario, model)
    f_i, f_o = abs(wi) / (2 * math.pi), abs(wi * ratio) / (2 * math.pi)
    if f_i == 0.0 or f_o == 0.0:
        return  # no rotation: the run is not analysed
    window = scenario.analysis.window_s
    need = shortest_window(f_i, f_o, scenario.analysis,
                           0.5 / scenario.simulation.output_interval_s)
    if window < need.window_s:
        raise ModelFileError(
            f"{Path(scenario.source).name}: analysis.window_s = {window:g} s is too short "
            f"to separate f_i = {f_i:.4g} Hz, f_o = {f_o:.4g} Hz and their combinations: "
            f"{need.pair} are {need.spacing_hz:.4g} Hz apart; expected window_s >= "
            f"{need.window_s:.4g} s ({RESOLUTION_PERIODS:g} periods of {need.spacing_hz:.4g} Hz)")


def check_current_limit(scenario: Scenario, model: MSDSModel) -> None:
    """Refuse a controller ``current_limit`` parameter that differs from the scenario's
    ``controller.current_limit_a`` (the limit the master supervises and clamps by).

    Raises
    ------
    ModelFileError
        One line naming the file, both fields and their values (A).
    """
    spec = scenario.units.get("controller")
    value = spec.parameters.get(spec.fmu_name("current_limit")) if spec is not None else None
    if value is None:
        return
    limit = controller_parameters(model, scenario).current_limit_a
    if not isinstance(value, int | float) or isinstance(value, bool) or float(value) != limit:
        raise ModelFileError(
            f"{Path(scenario.source).name}: units.controller.parameters.current_limit = "
            f"{value!r} A differs from controller.current_limit_a = {limit:g} A, the limit the "
            "master supervises and clamps by; set the limit once, in [controller] "
            "current_limit_a")


def check_before_run(scenario: Scenario, model: MSDSModel) -> None:
    """:func:`check_analysis_window` and :func:`check_current_limit` (``ModelFileError``)."""
    check_analysis_window(scenario, model)
    check_current_limit(scenario, model)
