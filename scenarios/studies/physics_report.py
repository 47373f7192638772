"""The physics-core report of a model: modes, closed-loop stability, AMB laws, a linear run.

``msds physics`` writes, for one model file (default: the reference MSDS):

* ``modes.json``: the first damped natural frequencies at standstill with given
  linear supports at the AMB nodes, and a Campbell diagram (``campbell.png``);
* ``stability.json``: the continuous closed loop (FE rotor + Eq. 3-4 + PID) and the
  sampled loop (one-step map at the default step) over 100-400 rad/s;
* ``amb.json``, ``capacity_curves.csv``, ``capacity_curves.png``: k_i and k_s of
  each AMB model at the centre against Eq. 4, and the paper's Fig. 5 curves;
* ``unbalance.json``, ``disk1_time_history.png``: a monolithic time-domain run of
  the conventional MSDS against the frequency-domain steady state at f_i and f_o.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from amb_nmcm.capacity import bearing_capacity_curves
from amb_nmcm.capacity_plot import plot_bearing_capacity
from amb_nmcm.force_law import linearize, make_force_law
from amb_nmcm.linear_law import linear_coefficients
from controller.closed_loop import (
    ConventionalMSDS,
    stability_over_speed,
    unbalance_response,
)
from controller.sampled_loop import sampled_loop_stability
from controller.sampled_machine import sampled_unbalance_response
from fmus.model_data.model import MSDSModel
from rotor_fe.assembly import RotorSystem, assemble
from rotor_fe.campbell_plot import campbell_figure
from rotor_fe.modal import campbell, modal_analysis
from scenarios.analysis.harmonics import fit_harmonics
from scenarios.studies.monolithic import MonolithicSettings, run_conventional_monolithic

__all__ = ["ReportSettings", "write_physics_report"]


@dataclass(frozen=True)
class ReportSettings:
    """What the report computes.

    Parameters
    ----------
    support_stiffness_n_m, support_damping_ns_m : float
        Linear supports at the AMB nodes for the standstill modes.
    n_modes : int
        Modes listed.
    speeds_rad_s : tuple of float
        Inner-rotor speeds of the stability scan (rad/s).
    run : MonolithicSettings
        Time settings of the monolithic run.
    settle_time_s : float
        Start of the window in which amplitudes are fitted (s).
    """

    support_stiffness_n_m: float = 2.0e5
    support_damping_ns_m: float = 300.0
    n_modes: int = 8
    speeds_rad_s: tuple[float, ...] = tuple(np.linspace(100.0, 400.0, 13))
    run: MonolithicSettings = MonolithicSettings(step_s=2.5e-5, stop_time_s=2.0, record_every=4)
    settle_time_s: float = 1.0


def _modes(model: MSDSModel, system: RotorSystem, s: ReportSettings) -> dict:
    result = modal_analysis(system, 0.0, model.operation.speed_ratio,
                            s.support_stiffness_n_m, s.support_damping_ns_m)
    return {
        "support_stiffness_n_m": s.support_stiffness_n_m,
        "support_damping_ns_m": s.support_damping_ns_m,
        "modes": [
            {"frequency_hz": float(f), "damping_ratio": float(z), "whirl": w}
            for f, z, w in list(zip(result.frequencies_hz, result.damping_ratios,
                                    result.whirl, strict=True))[: s.n_modes]
        ],
    }


def _stability(loop: ConventionalMSDS, s: ReportSettings) -> dict:
    cont = stability_over_speed(loop, np.array(s.speeds_rad_s))
    sampled = [
        sampled_loop_stability(loop, w, s.run.step_s, s.run.gamma, s.run.beta, coupling)
        for coupling in ("tight", "explicit") for w in s.speeds_rad_s
    ]
    n = len(s.speeds_rad_s)
    return {
        "speeds_rad_s": list(s.speeds_rad_s),
        "continuous": {
            "stable": cont.stable,
            "max_real_part_1_s": cont.max_real_part_1_s.tolist(),
            "least_damping_ratio": cont.least_damping_ratio.tolist(),
            "least_damped_frequency_hz": cont.least_damped_frequency_hz.tolist(),
        },
        "sampled": {
            "step_s": s.run.step_s, "gamma": s.run.gamma, "beta": s.run.beta,
            **{
                coupling: {
                    "stable": all(r.stable for r in sampled[k * n:(k + 1) * n]),
                    "spectral_radius": [r.spectral_radius for r in sampled[k * n:(k + 1) * n]],
                    "growth_rate_1_s": [r.growth_rate_1_s for r in sampled[k * n:(k + 1) * n]],
                }
                for k, coupling in enumerate(("tight", "explicit"))
            },
        },
    }


def _amb(model: MSDSModel, out: Path) -> dict:
    k_i_eq4, k_s_eq4 = linear_coefficients(model.amb)
    laws = {m: linearize(make_force_law(model.amb, m)) for m in ("nmcm", "linear")}
    curves = bearing_capacity_curves(model.amb)
    with (out / "capacity_curves.csv").open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["eccentricity_ratio", "control_current_a", "nmcm_force_n",
                         "linear_force_n"])
        for k, e in enumerate(curves.eccentricity_ratio):
            for j, i in enumerate(curves.control_current_a):
                writer.writerow([e, i, curves.nmcm_force_n[k, j], curves.linear_force_n[k, j]])
    plot_bearing_capacity(curves).savefig(out / "capacity_curves.png", dpi=120)
    return {
        "eq4": {"k_i_n_a": k_i_eq4, "k_s_n_m": k_s_eq4},
        **{m: {"k_i_n_a": ki, "k_s_n_m": ks} for m, (ki, ks) in laws.items()},
    }


def _unbalance(model: MSDSModel, loop: ConventionalMSDS, s: ReportSettings, out: Path) -> dict:
    op = model.operation
    system = loop.system
    disk1 = model.rotor.disk("disk1").node
    t0 = time.perf_counter()
    run = run_conventional_monolithic(loop, op.omega_inner_rad_s, s.run)
    wall = time.perf_counter() - t0
    refs = {
        "continuous_pid": unbalance_response(loop, op.omega_inner_rad_s),
        "sampled_pid": sampled_unbalance_response(loop, op.omega_inner_rad_s, s.run.step_s),
    }
    ref = refs["sampled_pid"]
    freqs = np.array([ref.frequency_inner_hz, ref.frequency_outer_hz])
    settled = run.t_s >= s.settle_time_s
    probes = {}
    for node in run.nodes:
        x = run.node_history(node)
        fit = [np.abs(fit_harmonics(run.t_s[settled], x[settled, c], freqs)[0]) for c in (0, 1)]
        probes[str(node)] = {
            "time_domain_m": {"x_fi": fit[0][0], "x_fo": fit[0][1],
                              "y_fi": fit[1][0], "y_fo": fit[1][1]},
            **{name: r.amplitude(system, node) for name, r in refs.items()},
        }
    fig = Figure(figsize=(8, 4))
    ax = fig.add_subplot()
    x1 = run.node_history(disk1)
    ax.plot(run.t_s, x1[:, 0] * 1e6, lw=0.6, label="x")
    ax.plot(run.t_s, x1[:, 1] * 1e6, lw=0.6, label="y")
    ax.axvline(s.settle_time_s, color="k", ls=":", lw=0.8, label="fit window start")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("disk 1 displacement (µm)")
    ax.set_title(f"Conventional MSDS, monolithic run, ω_i = {op.omega_inner_rad_s:g} rad/s")
    ax.legend(loc="upper right")
    fig.savefig(out / "disk1_time_history.png", dpi=120)
    return {
        "omega_inner_rad_s": op.omega_inner_rad_s,
        "omega_outer_rad_s": op.omega_outer_rad_s,
        "f_i_hz": float(freqs[0]), "f_o_hz": float(freqs[1]),
        "step_s": s.run.step_s, "stop_time_s": s.run.stop_time_s,
        "fit_window_s": [s.settle_time_s, s.run.stop_time_s],
        "wall_time_s": wall,
        "probes": {k: {r: {c: float(v) for c, v in d.items()} for r, d in p.items()}
                   for k, p in probes.items()},
    }


def write_physics_report(model: MSDSModel, out: Path,
                         settings: ReportSettings | None = None) -> dict:
    """Compute the report and write its files into ``out``; returns the summary."""
    s = settings or ReportSettings()
    out.mkdir(parents=True, exist_ok=True)
    system = assemble(model.rotor)
    loop = model.conventional_loop(system)
    summary = {
        "model_file": model.source,
        "modes": _modes(model, system, s),
        "stability": _stability(loop, s),
        "amb": _amb(model, out),
        "unbalance": _unbalance(model, loop, s, out),
    }
    camp = campbell(system, np.linspace(0.0, 400.0, 41), model.operation.speed_ratio,
                    s.support_stiffness_n_m, s.support_damping_ns_m)
    campbell_figure(camp).savefig(out / "campbell.png", dpi=120)
    for name in ("modes", "stability", "amb", "unbalance"):
        (out / f"{name}.json").write_text(json.dumps(summary[name], indent=2))
    return summary
