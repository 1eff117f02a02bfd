"""The supervisor's self-test before a frontal run (``exotraj.control.supervisor.self_test``,
the sagittal loop's rule): refuse (``SelfTestRefused``) when a motor of the plant cannot
deliver the largest torque the plan asks of it (the plan's joint torques, every 10 ms), or
when the weight at rest (the plant's: what the footplate sensors sum to) differs from the
model's that the controller was made on by more than the tolerance.

The per-cycle watch and the safe stop: ``exotraj.simulation.frontal.safe_stop``.
"""

from __future__ import annotations

import numpy as np

from exotraj.control.supervisor import SupervisorSettings, self_test
from exotraj.model.frontal.dynamics import FrontalDynamics
from exotraj.reference.plan_result import Plan

__all__ = ["self_test_frontal"]

#: The self-test reads the plan's torques every this long [s].
EVERY_S = 0.01


def self_test_frontal(plan: Plan, model: FrontalDynamics, plant: FrontalDynamics,
                      settings: SupervisorSettings | None = None) -> None:
    """Refuse the run of ``plan`` (module docstring): ``model`` the controller's dynamics,
    ``plant`` the device's (its motors' limits ``tau_max`` [N m], its robot's mass [kg])."""
    settings = settings or SupervisorSettings()
    step = max(1, int(round(EVERY_S * float(plan.protocol.rate_hz))))
    need = np.asarray(plan.torque_nm, dtype=float)[::step]
    self_test(need, np.asarray(plant.tau_max, dtype=float), tuple(model.robot.joint_names),
              model.robot.total_mass_kg, plant.robot.total_mass_kg, settings.weight_tolerance)
