"""Timing of the bearing force laws: scalar path and vectorised batch.

Run from the repository root::

    PYTHONPATH=. python benchmarks/bench_nmcm.py

Prints, for the NMCM and the linear law of the reference AMB, the median time of
one single-bearing evaluation (both axes, ``law.forces``) and the time per rotor
position of a vectorised batch of 10,000 positions (``law.forces_many``). The
co-simulation calls the scalar path for three bearings every 100 µs.
"""

from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

from amb_nmcm import make_force_law
from fmus.model_data.model import load_model

MODEL_FILE = Path(__file__).resolve().parents[1] / "fmus" / "model_data" / "reference_msds.toml"
BATCH = 10_000
CALLS_PER_BLOCK = 2_000
BLOCKS = 25


def _operating_points(n: int, gap_m: float) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(20240601)
    radius = rng.uniform(0.0, 0.5 * gap_m, n)
    angle = rng.uniform(0.0, 2.0 * np.pi, n)
    return (radius * np.cos(angle), radius * np.sin(angle),
            rng.uniform(-3.0, 3.0, n), rng.uniform(-3.0, 3.0, n))


def median_scalar_us(law, points: tuple[np.ndarray, ...]) -> float:
    """Median over blocks of the mean time of one ``law.forces`` call (µs)."""
    args = list(zip(*(p.tolist() for p in points), strict=True))[:CALLS_PER_BLOCK]
    forces = law.forces
    forces(*args[0])  # compile / warm up
    samples = []
    for _ in range(BLOCKS):
        start = time.perf_counter_ns()
        for a in args:
            forces(*a)
        samples.append((time.perf_counter_ns() - start) / len(args) / 1e3)
    return statistics.median(samples)


def batch_us_per_position(law, points: tuple[np.ndarray, ...]) -> float:
    """Median time per rotor position of one vectorised batch (µs)."""
    law.forces_many(*points)  # compile / warm up
    samples = []
    for _ in range(9):
        start = time.perf_counter_ns()
        law.forces_many(*points)
        samples.append((time.perf_counter_ns() - start) / points[0].size / 1e3)
    return statistics.median(samples)


def main() -> None:
    params = load_model(MODEL_FILE).amb
    points = _operating_points(BATCH, params.air_gap_m)
    print(f"{'model':8s} {'scalar (us/eval)':>18s} {'batch of 10,000 (us/position)':>31s}")
    for model in ("nmcm", "linear"):
        law = make_force_law(params, model)
        scalar = median_scalar_us(law, points)
        batch = batch_us_per_position(law, points)
        print(f"{model:8s} {scalar:18.3f} {batch:31.4f}")


if __name__ == "__main__":
    main()
