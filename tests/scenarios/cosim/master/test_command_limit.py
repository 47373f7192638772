"""U_big, U_huge: an external controller's commands beyond the current limit are clamped
by the master to the limit, counted and named; a command of 1e300 A is 3 A, no overflow.

The external controller is the project's PID behind a proxy that rewrites its current
outputs (a vendor FMU's place in the system description): the reference is the same
proxy sending the limit itself, so a clamped run must equal it bit for bit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from scenarios.cosim.master.co_simulation import CoSimulation
from scenarios.cosim.master.command_limit import CommandLimit
from scenarios.runs.run import master_settings, prepare, summarise
from scenarios.runs.units_setup import close_all, open_units, operation_signals
from tests.scenarios.scenario_builders import scenario_from

CURRENTS = [f"i_{a}_amb{k}" for k in (1, 2, 3) for a in ("x", "y")]
LIMIT_A = 3.0


class _Proxy:
    """A controller handle whose current outputs become ``rewrite(i)`` (A)."""

    def __init__(self, inner, rewrite) -> None:
        self._inner, self._rewrite = inner, rewrite
        self._refs = np.array([inner.variables[n].value_reference for n in CURRENTS])

    def __getattr__(self, name):
        return getattr(self._inner, name)

    def get_real(self, port) -> None:
        self._inner.get_real(port)
        at = np.flatnonzero(np.isin(port.vr, self._refs))
        port.values[at] = self._rewrite(port.values[at])


def _run(rewrite, vendor: bool = True):
    """0.02 s of Fig. 10 (linear law, native units), the controller's currents rewritten."""
    scenario = scenario_from(stop_time_s=0.02)
    model, system = prepare(scenario)
    if vendor:  # the description names a vendor's FMU: the master clips its commands
        units = dict(system.units)
        units["controller"] = dataclasses.replace(units["controller"], fmu="/vendor/Board.fmu")
        system = dataclasses.replace(system, units=units)
    handles = open_units(prepare(scenario)[1], scenario, model, "linear", "native")
    try:
        handles["controller"] = _Proxy(handles["controller"], rewrite)
        result = CoSimulation(system, handles, operation_signals(scenario, model),
                              master_settings(scenario, model)).run()
    finally:
        close_all(handles)
    return scenario, model, result


def _bang(magnitude: float):
    """Full command of ``magnitude`` A in the direction the PID asks for (0 stays 0)."""
    return lambda i: np.sign(i) * magnitude


@pytest.fixture(scope="module")
def reference():
    return _run(_bang(LIMIT_A))[2]


@pytest.mark.parametrize("magnitude", [50.0, 1e300])
def test_commands_beyond_the_limit_are_clamped_counted_and_named(reference, magnitude):
    scenario, model, result = _run(_bang(magnitude))
    assert result.verdict.status == reference.verdict.status
    assert result.steps == reference.steps
    # the clamped run is the run of a controller that sends the limit itself
    assert result.series.values.tobytes() == reference.series.values.tobytes()
    for name in CURRENTS:
        assert np.max(np.abs(result.series.channel(f"controller.{name}"))) == LIMIT_A
    clamped = result.clamped_commands
    assert clamped["unit"] == "controller" and clamped["source"] == "FMU /vendor/Board.fmu"
    assert clamped["limit_a"] == LIMIT_A
    assert set(clamped["outputs"]) == set(CURRENTS)
    assert all(o["largest_a"] == magnitude for o in clamped["outputs"].values())
    # every sample of the 800 steps and the initialisation is beyond the limit on each
    # axis whose PID output is not exactly 0
    assert clamped["total"] == sum(o["count"] for o in clamped["outputs"].values())
    assert max(o["count"] for o in clamped["outputs"].values()) <= result.steps + 1
    assert clamped["message"].startswith(
        f"controller (FMU /vendor/Board.fmu) sent {clamped['total']} current command(s) "
        f"beyond the 3 A limit")
    assert f"largest {magnitude:.3g} A" in clamped["message"]
    summary, _ = summarise(scenario, model, "linear", "native", result, {})
    assert summary["clamped_commands"] == clamped


def test_commands_within_the_limit_are_untouched_and_not_reported(reference):
    assert reference.clamped_commands == {}
    # the built-in controller (no proxy rename): no clipping at all, as before
    _, _, own = _run(lambda i: i, vendor=False)
    assert own.clamped_commands == {}


def test_a_non_finite_command_is_left_to_the_supervision_which_names_it_with_its_unit():
    calls = []

    def later_inf(i):  # finite at the initialisation and the first steps, then inf
        calls.append(1)
        return i if len(calls) <= 10 else np.full_like(i, math.inf)

    _, _, result = _run(later_inf)
    assert result.verdict.status == "diverged"
    assert result.verdict.where == "controller.i_x_amb1"
    assert "unit 'controller': output i_x_amb1 (A) is inf at t = 0.00025 s" \
        in result.verdict.message
    assert result.clamped_commands == {}


def test_command_limit_clips_in_place_and_keeps_the_sign():
    bus = np.array([0.0, 50.0, -1e300, 2.0, math.nan])
    limit = CommandLimit("c", "UDP 127.0.0.1:1", ["a", "b", "c", "d"],
                         np.array([1, 2, 3, 4]), 3.0)
    limit.apply(bus, 0.5)
    assert_allclose(bus[:4], [0.0, 3.0, -3.0, 2.0])
    assert math.isnan(bus[4])  # left for the supervision
    assert limit.report()["outputs"] == {"a": {"count": 1, "largest_a": 50.0},
                                         "b": {"count": 1, "largest_a": 1e300}}
    assert limit.report()["first_time_s"] == 0.5
    with pytest.raises(ValueError, match="current_limit_a must be a finite current > 0 A"):
        CommandLimit("c", "", [], np.array([], dtype=np.intp), math.inf)
