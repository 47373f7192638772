r"""The rotor's side of the interface-Jacobian coupling with the AMB and controller units.

A Jacobi master (libcosim and most fixed-step engines) hands every unit the outputs of
the last communication point: the AMB force of a step was computed from the journal
position and current of the step before, and the controller's current from the
displacement of the step before. In this loop that one-step delay destabilises a
1.0-1.1 kHz FE mode (``controller.cosim_loop``). So the units exchange, besides their
values, the laws behind them, and the rotor evaluates them at its own newest state:

* each AMB outputs its local affine law per axis (:func:`amb_nmcm.force_law.local_affine_law`):
  :math:`f \approx f_0 + k_x x + k_i i`;
* the controller outputs its current :math:`i_c`, the displacement :math:`x_s` of the
  sample it came from, the affine law of its next sample :math:`i = b + G x`
  (:func:`controller.pid.next_sample_law`) and its limit.

Over a step from :math:`t_k` the rotor applies, per AMB axis, with :math:`x_k` its
displacement at :math:`t_k`,

.. math::

    i = \begin{cases} i_c & x_s = x_k \text{ (the controller has sampled } x_k\text{)}\\
        \operatorname{clip}(b + G x_k, \pm i_{max}) & \text{otherwise (Jacobi)}\end{cases}
    \qquad
    f = f_0 + (k_x - k_{x,0})\, x_k + k_i\, i + k_{x,0}\, x_{k+1},

the last term implicit in the Newmark step (:class:`rotor_fe.transient.DualRotorStepper`
with ``amb_stiffness_n_m`` = :math:`k_{x,0}`, the AMB stiffness at the first step). Under
Gauss-Seidel (rotor, controller, AMBs) :math:`x_s = x_k` and the AMB law is taken at
:math:`x_k`, so this is the tightly coupled negative stiffness; under Jacobi it gives
the Gauss-Seidel currents exactly for an unsaturated PID, and the force up to the
second-order remainder of the AMB's tangent. A controller without the law (a vendor
FMU) leaves ``i_limit`` at 0: its current is then used as it is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fmus.ports import CoSimUnit, Port, input_
from kernels.compiled_kernel import kernel

__all__ = ["AMB_AXES", "LAWS_CONNECTED", "LAWS_MISSING", "NOTHING_SET", "InterfaceCoupling",
           "affine_forces", "coupling_ports", "law_inputs_status", "predicted_currents"]

#: AMB axes in the order of the rotor's AMB forces (and of the controller's axes).
AMB_AXES = ("x_amb1", "y_amb1", "x_amb2", "y_amb2", "x_amb3", "y_amb3")


def _amb_names(kind: str) -> list[str]:
    """Per AMB axis, the rotor input of one part of the AMB law (``fx0_amb1``, ...)."""
    derivative = {"f0": "{a}0", "dfdx": "d{a}_d{c}", "dfdi": "d{a}_di{c}"}[kind]
    names = []
    for axis in AMB_AXES:
        coordinate, amb = axis.split("_")
        names.append(derivative.format(a=f"f{coordinate}", c=coordinate) + f"_{amb}")
    return names


def coupling_ports() -> list[Port]:
    """The rotor's inputs of the AMB laws and the controller law, all default 0."""
    ports = []
    texts = {"f0": ("N", "force at zero displacement and current of the affine law of"),
             "dfdx": ("N/m", "displacement derivative of the force of"),
             "dfdi": ("N/A", "current derivative of the force of")}
    for kind, (unit, text) in texts.items():
        for name, axis in zip(_amb_names(kind), AMB_AXES, strict=True):
            ports.append(input_(name, unit, f"{text} AMB {axis[-1]} along {axis[0]}"))
    for axis in AMB_AXES:
        where = f"axis {axis[0]} of AMB {axis[-1]}"
        ports += [
            input_(f"i_{axis}", "A", f"controller current of {where}"),
            input_(f"x_sampled_{axis}", "m", f"displacement of the controller's last sample, "
                   f"{where}"),
            input_(f"i_next0_{axis}", "A", f"controller's next-sample law at zero, {where}"),
            input_(f"di_next_dx_{axis}", "A/m", f"controller's next-sample law slope, {where}"),
        ]
    ports.append(input_("i_limit", "A", "controller current limit; 0 = no controller law"))
    return ports


@kernel
def predicted_currents(values: NDArray[np.float64], x_now: NDArray[np.float64],
              idx: NDArray[np.intp], limit_vr: int, out: NDArray[np.float64]) -> None:
    """:meth:`InterfaceCoupling.currents`, compiled, into ``out`` (A); ``idx`` rows:
    the value references of the current, the sampled displacement, the bias, the gain."""
    limit = values[limit_vr]
    for k in range(out.size):
        out[k] = values[idx[0, k]]
        if limit > 0.0 and values[idx[1, k]] != x_now[k]:
            predicted = values[idx[3, k]] * x_now[k]
            predicted += values[idx[2, k]]
            out[k] = min(max(predicted, -limit), limit)


#: :func:`law_inputs_status`: a law input is not 0 / nothing set yet / forces but no laws.
LAWS_CONNECTED, NOTHING_SET, LAWS_MISSING = 0, 1, 2


@kernel
def law_inputs_status(values: NDArray[np.float64], idx: NDArray[np.intp],
                      force_vr: NDArray[np.intp]) -> int:
    """Whether the AMBs' laws are connected: :data:`LAWS_CONNECTED` if a law input (f0,
    k_x, k_i of any axis; ``idx`` rows) is not 0, else :data:`LAWS_MISSING` if a force
    input ``values[force_vr]`` is not 0 (the forces connected, the laws not), else
    :data:`NOTHING_SET`."""
    for r in range(idx.shape[0]):
        for k in range(idx.shape[1]):
            if values[idx[r, k]] != 0.0:
                return LAWS_CONNECTED
    for k in range(force_vr.size):
        if values[force_vr[k]] != 0.0:
            return LAWS_MISSING
    return NOTHING_SET


@kernel
def affine_forces(values: NDArray[np.float64], x_now: NDArray[np.float64], idx: NDArray[np.intp],
            nominal: NDArray[np.float64], currents: NDArray[np.float64],
            out: NDArray[np.float64]) -> None:
    """:meth:`InterfaceCoupling.forces`, compiled, into ``out`` (N); ``idx`` rows: the
    value references of f0, k_x, k_i."""
    for k in range(out.size):
        kx = values[idx[1, k]] - nominal[k]
        kx *= x_now[k]
        out[k] = values[idx[0, k]] + kx
        out[k] += values[idx[2, k]] * currents[k]


class InterfaceCoupling:
    """Reads the law inputs of a rotor unit and forms the AMB forces of a step.

    Parameters
    ----------
    unit : CoSimUnit
        The rotor unit whose ports include :func:`coupling_ports`.
    compiled : bool
        Use the compiled kernels (False: numpy, the same numbers).
    """

    def __init__(self, unit: CoSimUnit, compiled: bool = True) -> None:
        self.compiled = compiled
        vr = unit.value_references
        self._real = unit.real
        self._f0 = vr(_amb_names("f0"))
        self._kx = vr(_amb_names("dfdx"))
        self._ki = vr(_amb_names("dfdi"))
        self._current = vr([f"i_{a}" for a in AMB_AXES])
        self._sampled = vr([f"x_sampled_{a}" for a in AMB_AXES])
        self._bias = vr([f"i_next0_{a}" for a in AMB_AXES])
        self._gain = vr([f"di_next_dx_{a}" for a in AMB_AXES])
        self._limit = unit.value_reference("i_limit")
        n = len(AMB_AXES)
        self._buffers = {name: np.zeros(n) for name in
                         ("f0", "kx", "ki", "current", "sampled", "bias", "gain", "predicted")}
        self.nominal_stiffness_n_m = np.zeros(n)
        self._current_idx = np.vstack([self._current, self._sampled, self._bias, self._gain])
        self._force_idx = np.vstack([self._f0, self._kx, self._ki])

    def laws_status(self, force_vr: np.ndarray) -> int:
        """:func:`law_inputs_status` of the unit's values (the Python source: the
        reference path)."""
        return int(law_inputs_status.py_func(self._real, self._force_idx, force_vr))

    def take_nominal_stiffness(self) -> np.ndarray:
        """Store the AMBs' present displacement stiffness as the implicit one (N/m)."""
        np.take(self._real, self._kx, out=self.nominal_stiffness_n_m)
        return self.nominal_stiffness_n_m

    def currents(self, x_now_m: np.ndarray) -> np.ndarray:
        """The current of each AMB axis over the coming step (A); see the module doc."""
        b = self._buffers
        if self.compiled:
            predicted_currents(self._real, x_now_m, self._current_idx, self._limit, b["current"])
            return b["current"]
        real = self._real
        np.take(real, self._current, out=b["current"])
        limit = float(real[self._limit])
        if limit > 0.0:
            np.take(real, self._sampled, out=b["sampled"])
            stale = b["sampled"] != x_now_m
            if stale.any():
                np.take(real, self._bias, out=b["bias"])
                np.take(real, self._gain, out=b["gain"])
                np.multiply(b["gain"], x_now_m, out=b["predicted"])
                b["predicted"] += b["bias"]
                np.clip(b["predicted"], -limit, limit, out=b["predicted"])
                np.copyto(b["current"], b["predicted"], where=stale)
        return b["current"]

    def forces(self, x_now_m: np.ndarray, currents_a: np.ndarray, out: np.ndarray) -> np.ndarray:
        """``f0 + (k_x - k_x0) x_now + k_i i`` per AMB axis (N), into ``out``."""
        if self.compiled:
            affine_forces(self._real, x_now_m, self._force_idx, self.nominal_stiffness_n_m,
                    currents_a, out)
            return out
        b = self._buffers
        real = self._real
        np.take(real, self._f0, out=out)
        np.take(real, self._kx, out=b["kx"])
        np.take(real, self._ki, out=b["ki"])
        b["kx"] -= self.nominal_stiffness_n_m
        b["kx"] *= x_now_m
        out += b["kx"]
        np.multiply(b["ki"], currents_a, out=b["ki"])
        out += b["ki"]
        return out
