"""Time one Newmark step and one DualRotorStepper.advance of the reference model.

Run from the repository root::

    python benchmarks/bench_newmark.py [n_steps]

Prints the median wall time per call (us), timed call by call with
``time.perf_counter_ns`` over ``n_steps`` calls (default 20,000), for the paper's mesh
(1 element per span, 36 DOFs) and a refined one. For comparison it also times the
textbook step with ``scipy.linalg.lu_solve`` on the reused factorisation and two
matrix-vector products, the alternative to the precomputed step operator.

On a small multi-core machine run with ``OPENBLAS_NUM_THREADS=1``: threaded BLAS made
the operator rebuild at 120 DOFs ~11 ms instead of ~0.9 ms on a 2-core box.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rotor_fe.assembly import RotorSystem, assemble  # noqa: E402
from rotor_fe.newmark import DEFAULT_BETA, DEFAULT_GAMMA, NewmarkIntegrator  # noqa: E402
from rotor_fe.parameters import RotorModel  # noqa: E402
from rotor_fe.transient import DualRotorStepper  # noqa: E402

H = 1e-4


def _reference_model() -> RotorModel:
    from fmus.model_data.model import load_model

    return load_model().rotor


def _median_us(call, n: int) -> float:
    times = np.empty(n)
    clock = time.perf_counter_ns
    for k in range(n):
        t0 = clock()
        call()
        times[k] = clock() - t0
    return float(np.median(times)) * 1e-3


def _lu_step_us(system: RotorSystem, D: np.ndarray, n: int) -> float:
    """Textbook Newmark step: predictors, lu_solve, correctors (preallocated buffers)."""
    M, K = system.M, system.K
    g, b = DEFAULT_GAMMA, DEFAULT_BETA
    lu = scipy.linalg.lu_factor(M + g * H * D + b * H * H * K)
    q, v, a, f = (np.zeros(system.n_dof) for _ in range(4))
    qt, vt, rhs, tmp = (np.zeros(system.n_dof) for _ in range(4))

    def step() -> None:
        np.multiply(a, H * H * (0.5 - b), out=qt)
        np.add(qt, q, out=qt)
        np.multiply(v, H, out=tmp)
        np.add(qt, tmp, out=qt)
        np.multiply(a, H * (1 - g), out=vt)
        np.add(vt, v, out=vt)
        np.matmul(K, qt, out=rhs)
        np.matmul(D, vt, out=tmp)
        np.add(rhs, tmp, out=rhs)
        np.subtract(f, rhs, out=rhs)
        a[...] = scipy.linalg.lu_solve(lu, rhs, check_finite=False)
        np.multiply(a, b * H * H, out=tmp)
        np.add(qt, tmp, out=q)
        np.multiply(a, g * H, out=tmp)
        np.add(vt, tmp, out=v)

    return _median_us(step, n)


def main(n_steps: int = 20_000) -> None:
    base = _reference_model()
    print(f"median time per call over {n_steps} calls, h = {H} s")
    for n_el in (1, 2, 4):
        system = assemble(dataclasses.replace(base, elements_per_span=n_el))
        wi, wo = 200.0, 240.0
        D = system.velocity_matrix(wi, wo)
        nm = NewmarkIntegrator(system.M, system.K, D, H)
        f = np.zeros(system.n_dof)
        t_step = _median_us(lambda nm=nm, f=f: nm.step(f), n_steps)
        t_lu = _lu_step_us(system, D, n_steps)
        st = DualRotorStepper(system, H, omega_inner0_rad_s=wi, omega_outer0_rad_s=wo)
        amb = np.zeros(6)
        t_adv = _median_us(lambda st=st, amb=amb, wi=wi, wo=wo: st.advance(amb, wi, wo), n_steps)
        t0 = time.perf_counter()
        for _ in range(20):
            nm.set_velocity_matrix(D)
        t_build = (time.perf_counter() - t0) / 20 * 1e6
        print(
            f"elements/span {n_el} ({system.n_dof:3d} DOFs): Newmark step {t_step:6.2f} us | "
            f"lu_solve step {t_lu:6.2f} us | advance {t_adv:6.2f} us | "
            f"operator rebuild (speed change) {t_build:7.1f} us"
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20_000)
