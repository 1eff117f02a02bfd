"""The single-stance plant of the frontal design, at the exercise's posture.

- ``frontal_robot``: the single-stance Pinocchio model of a patient in the default exoskeleton.
- ``protocol_single_stance``: the posture at which a shipped protocol (``weight_shift``;
  ``step_machine`` has the same) enters single stance.
- ``single_stance_posture``: that posture balanced along the parallelogram direction
  (``model.frontal.plant.balance_along_parallelogram``: the COG exactly over the passive stance
  ankle, the only equilibrium of the under-actuated model, [0073]-[0074]).

The linearization, the controllability and the Gramian live in ``model.frontal.plant`` (one
home for the design and the run-time LQR).
"""

from __future__ import annotations

import numpy as np

from exotraj.errors import DesignError
from exotraj.model.exoskeleton import Exoskeleton
from exotraj.model.frontal.plant import balance_along_parallelogram
from exotraj.model.robot import Robot

__all__ = ["frontal_robot", "protocol_single_stance", "single_stance_posture"]


def frontal_robot(height_m: float = 1.75, mass_kg: float = 75.0, stance: str = "right",
                  exoskeleton: Exoskeleton | None = None) -> Robot:
    """The single-stance Pinocchio model of a patient in ``exoskeleton`` (None: the default)."""
    from exotraj.model import Patient, build_urdf, robot_from_xml

    name = f"frontal_{stance}"
    device = exoskeleton or Exoskeleton()
    return robot_from_xml(build_urdf(name, Patient(height_m, mass_kg), device).xml, name)


def protocol_single_stance(robot: Robot, exercise: str = "weight_shift") -> np.ndarray:
    """The posture [rad] (``robot``'s joints) at which ``exercise`` enters single stance; for
    a robot standing on the other foot, the mirrored posture (the URDF mirrors the roll axes,
    so the same angles of the mirrored joints are the mirrored posture)."""
    from exotraj.protocol.catalogue import load_exercise

    protocol = load_exercise(exercise)
    for i, phase in enumerate(protocol.phases):
        if phase.support == "single":
            angles = dict(zip(protocol.joint_names, protocol.keyframes_rad[i], strict=True))
            if robot.joint_names[0] not in angles:
                swap = {"right": "left", "left": "right"}
                angles = {
                    swap[n.split("_", 1)[0]] + "_" + n.split("_", 1)[1]: a
                    for n, a in angles.items()
                }
            missing = [n for n in robot.joint_names if n not in angles]
            if missing:
                raise DesignError(
                    f"exercise {exercise!r} has no angle for {missing} of {robot.name}"
                )
            return np.array([angles[n] for n in robot.joint_names])
    raise DesignError(f"exercise {exercise!r} has no single-stance phase")


def single_stance_posture(
    robot: Robot, start_rad: np.ndarray | None = None, exercise: str = "weight_shift"
) -> np.ndarray:
    """The balanced single-stance posture [rad] (module docstring), from ``start_rad`` (all
    joints of ``robot``) or from where ``exercise`` enters single stance."""
    q = protocol_single_stance(robot, exercise) if start_rad is None else np.array(start_rad, float)
    if q.shape != (robot.nq,):
        raise DesignError(
            f"start_rad: expected {robot.nq} angles {robot.joint_names}, got shape {q.shape}"
        )
    from exotraj.model.linearize import check_within_limits

    check_within_limits(robot, q, "single-stance start posture")
    return balance_along_parallelogram(robot, q)
