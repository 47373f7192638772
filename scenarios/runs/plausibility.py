"""Physical plausibility of a scenario: warnings, not errors (the run still goes on).

A speed beyond :data:`MAX_SPEED_RAD_S` or a static load beyond what the three bearings
can carry at the current limit is legal input, but hardly what was meant; the command
prints one warning line per finding, with the number, and runs (a touchdown or a
saturation is then the likely verdict).
"""

from __future__ import annotations

from pathlib import Path

from amb_nmcm.linear_law import linear_coefficients
from fmus.model_data.model import MSDSModel
from scenarios.runs.scenario_file import Scenario
from scenarios.runs.units_setup import controller_parameters, start_speeds

__all__ = ["MAX_SPEED_RAD_S", "plausibility_warnings"]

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
    return found
