"""What ``FrontalController`` computes once per sample (``references``, ``foot_lift_m``)
equals a fresh computation whenever one of its inputs changes: the admittance's offset, the
ankle's lean, the design, the reference itself (the safe stop swaps it)."""

from __future__ import annotations

import numpy as np

from exotraj.control.frontal.controller import FrontalController
from exotraj.model import Exoskeleton
from exotraj.model.frontal.dynamics import build_frontal_dynamics
from exotraj.simulation.frontal.scenarios import _build_controller


def _fresh_references(ctrl: FrontalController, t: float) -> np.ndarray:
    """plan + G yz + g_lean lean (passive ankle), in numpy."""
    design = ctrl.design
    return (ctrl.ref.sample("q", t) + design.foot_gain @ ctrl.foot_offset_m
            + design.ankle_gain * ctrl.ankle_lean_rad)


def test_the_references_follow_every_input(weight_shift_plan) -> None:
    dyn = build_frontal_dynamics(weight_shift_plan.patient)
    ctrl = _build_controller(weight_shift_plan, dyn, Exoskeleton(), "passive", "plan", True)
    ctrl.command(0.0, ctrl.ref.sample("q", 0.0), ctrl.ref.sample("v", 0.0), False)
    t = 3.0
    checks = [
        lambda: None,
        lambda: ctrl.update_admittance(np.array([30.0, -20.0]), 1e-3, frozen=False,
                                       ankle_torque_nm=5.0),
        lambda: setattr(ctrl, "ankle_lean_rad", 0.01),
        lambda: setattr(ctrl, "design", ctrl.designs[-1][1]),
    ]
    for change in checks:
        change()
        q_ref, v_ref = ctrl.references(t)
        assert np.allclose(q_ref, _fresh_references(ctrl, t), rtol=0.0, atol=1e-15)
        assert np.array_equal(v_ref, ctrl.ref.sample("v", t))
        assert ctrl.references(t)[0] is q_ref  # asked again: the same, not recomputed
    other = type(ctrl.ref)(weight_shift_plan, overrides={
        "q": np.asarray(weight_shift_plan.angle_rad) + 0.01})
    ctrl.ref = other
    assert np.allclose(ctrl.references(t)[0], _fresh_references(ctrl, t), rtol=0.0, atol=1e-15)


def test_the_foot_lift_follows_the_offset(weight_shift_plan) -> None:
    dyn = build_frontal_dynamics(weight_shift_plan.patient)
    ctrl = _build_controller(weight_shift_plan, dyn, Exoskeleton(), "passive", "plan", True)
    q0, v0 = ctrl.ref.sample("q", 0.0), ctrl.ref.sample("v", 0.0)
    ctrl.command(0.0, q0, v0, True)
    ctrl.command(0.001, q0, v0, False)  # single stance from 1 ms
    t = 0.3
    first = ctrl.foot_lift_m(t)
    ctrl.foot_offset_m = ctrl.foot_offset_m + np.array([0.0, 0.003])
    second = ctrl.foot_lift_m(t)
    ctrl._foot_lift = None  # a fresh computation
    assert second == ctrl.foot_lift_m(t) and second != first
