"""Does the answer depend on the master? One scenario under Gauss-Seidel and Jacobi.

:func:`compare_masters` runs a scenario's AMB model under both couplings of the master
(and, optionally, with the rotor applying the AMB forces as given, ``amb_coupling =
"force"``, the coupling before the interface laws) and reports, per run, the verdict,
the disk-1 amplitudes at f_i and f_o (the same steady-state fit as ``msds run``) and
their deviation from the Gauss-Seidel run with the interface laws, plus the largest
difference of the rotor's recorded displacements. ``msds masters SCENARIO`` prints it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from scenarios.runs.run import prepare, run_model, summarise
from scenarios.runs.scenario_file import Scenario

__all__ = ["MasterRun", "compare_masters"]

_AMPLITUDES = ("x_fi_m", "x_fo_m", "y_fi_m", "y_fo_m")


@dataclass(frozen=True)
class MasterRun:
    """One run of the comparison.

    Attributes
    ----------
    label : str
        ``"gauss-seidel"``, ``"jacobi"``, or either with ``" (force)"``.
    verdict : str
        The run's verdict.
    settled : bool
        Whether the steady state was reached (else the amplitudes are those of the last
        analysis window, as ``msds run`` reports them).
    amplitudes_m : dict
        Disk-1 amplitudes (m) at f_i and f_o along x and y (keys of ``msds run``'s
        summary: ``x_fi_m`` ...), empty if the run has no analysis.
    deviation : dict
        Relative deviation of each amplitude from the reference run (-).
    max_rotor_difference : float
        Largest |difference| of a rotor displacement channel from the reference run,
        relative to that channel's range (-); NaN if the runs differ in length.
    macro_step_us : float
        Wall time per communication step (us).
    """

    label: str
    verdict: str
    settled: bool
    amplitudes_m: dict[str, float]
    deviation: dict[str, float]
    max_rotor_difference: float
    macro_step_us: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return dataclasses.asdict(self)


def _with(scenario: Scenario, coupling: str, force: bool) -> Scenario:
    sim = dataclasses.replace(scenario.simulation, coupling=coupling)
    units = dict(scenario.units)
    if force:
        from scenarios.cosim.system.description import UnitSpec

        units["rotor"] = UnitSpec("rotor", "DualRotor", "rotor",
                                  parameters={"amb_coupling": "force"})
    return dataclasses.replace(scenario, simulation=sim, units=units)


def compare_masters(scenario: Scenario, amb_model: str, backend: str = "native",
                    with_force_coupling: bool = False) -> list[MasterRun]:
    """Run ``scenario`` under Gauss-Seidel and Jacobi; the first run is the reference.

    Parameters
    ----------
    scenario : Scenario
        Any scenario; its ``simulation.coupling`` is overridden.
    amb_model : {"nmcm", "linear"}
        The AMB model.
    backend : {"native", "fmu"}
        Where the units run.
    with_force_coupling : bool
        Also run both masters with the rotor applying the AMB forces as given.
    """
    variants = [("gauss-seidel", False), ("jacobi", False)]
    if with_force_coupling:
        variants += [("gauss-seidel", True), ("jacobi", True)]
    runs, reference = [], None
    for coupling, force in variants:
        sc = _with(scenario, coupling, force)
        model, system = prepare(sc)
        result, stiffness = run_model(sc, amb_model, backend, model, system)
        summary, _ = summarise(sc, model, amb_model, backend, result, stiffness)
        probes = summary.get("analysis", {}).get("probes", {})
        settled = summary.get("analysis", {}).get("steady_state", {}).get("settled", False)
        amplitudes = {k: float(probes["disk1"][k]) for k in _AMPLITUDES} \
            if "disk1" in probes else {}
        series = result.series
        if reference is None:
            reference = (amplitudes, series)
        ref_amp, ref_series = reference
        deviation = {k: amplitudes[k] / ref_amp[k] - 1.0 for k in amplitudes if k in ref_amp}
        worst = math.nan
        if series.values.shape == ref_series.values.shape:
            columns = [k for k, n in enumerate(series.names) if n.startswith("rotor.")]
            ref = ref_series.values[:, columns]
            scale = np.ptp(ref, axis=0)
            scale[scale == 0.0] = 1.0
            worst = float(np.max(np.abs(series.values[:, columns] - ref) / scale))
        label = coupling + (" (force)" if force else "")
        runs.append(MasterRun(label, result.verdict.status, bool(settled), amplitudes,
                              deviation, worst, result.macro_step_us))
    return runs
