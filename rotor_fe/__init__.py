"""Finite-element model of the magnetically suspended dual rotor (physics only).

Modules: :mod:`~rotor_fe.parameters` (frozen input records), :mod:`~rotor_fe.elements`
(shaft, disk, bearing elements; DOF and sign conventions), :mod:`~rotor_fe.assembly`
(``assemble(model) -> RotorSystem``), :mod:`~rotor_fe.newmark` (one-step Newmark-beta),
:mod:`~rotor_fe.transient` (``DualRotorStepper``), :mod:`~rotor_fe.loads` (ramped disk
loads), :mod:`~rotor_fe.modal` (damped modes, Campbell data) and
:mod:`~rotor_fe.campbell_plot` (Campbell figure).
"""
