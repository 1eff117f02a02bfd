"""Each foot's share of a plan's ground reaction, recomputed with Pinocchio alone.

The whole ground reaction is the rate of change of momentum minus gravity (the RNEA root
wrench plus the welded stance foot's weight, as ``plan._verify``). Frontal plans: the free
foot takes the plan's contact force at its sole point (a point contact, so its centre of
pressure is that point), the stance foot the rest. The sagittal model pairs both feet: one
load, ``feet``. A foot's ankle roll torque is the x moment of its reaction about its ankle
(the stance foot's equals its ankle roll motor torque less the welded foot's own weight's
moment; the free foot has no roll joint in the model, it is the moment its ankle transmits).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.arrays import read_only
from exotraj.model import robot_from_xml
from exotraj.reference.plan_result import Plan

__all__ = ["UNLOADED_N", "FootLoad", "plan_foot_loads"]

#: Below this vertical force [N] a foot has no centre of pressure (NaN): it is off the floor
#: or merely touching it.
UNLOADED_N = 1.0
_G = 9.81


@dataclass(frozen=True, slots=True)
class FootLoad:
    """One foot's ground reaction over a plan, arrays (n_samples, ...).

    side: "right", "left" or "feet" (the sagittal pair); force_n: (n, 3) world axes [N];
    cop_m: (n, 2) its centre of pressure on the floor (x, y) [m], NaN where the vertical force
    is below ``UNLOADED_N``; ankle_m: (n, 3) its ankle's roll axis point [m];
    ankle_roll_torque_nm: (n,) the x moment of the reaction about that point [N m].
    """

    side: str
    force_n: np.ndarray
    cop_m: np.ndarray
    ankle_m: np.ndarray
    ankle_roll_torque_nm: np.ndarray

    def __post_init__(self) -> None:
        for name in ("force_n", "cop_m", "ankle_m", "ankle_roll_torque_nm"):
            object.__setattr__(self, name, read_only(getattr(self, name)))


def _centre_of_pressure(force: np.ndarray, moment: np.ndarray) -> np.ndarray:
    """(x, y) [m] of a wrench about the world origin (on the floor); NaN if unloaded."""
    loaded = force[:, 2] >= UNLOADED_N
    fz = np.where(loaded, force[:, 2], 1.0)
    cop = np.column_stack([-moment[:, 1] / fz, moment[:, 0] / fz])
    cop[~loaded] = np.nan
    return cop


def _load(side: str, force: np.ndarray, moment: np.ndarray, ankle: np.ndarray) -> FootLoad:
    about_ankle = moment - np.cross(ankle, force)
    return FootLoad(side, force, _centre_of_pressure(force, moment), ankle, about_ankle[:, 0])


def plan_foot_loads(plan: Plan) -> tuple[FootLoad, ...]:
    """(stance foot, free foot) of a frontal plan, (feet,) of a sagittal one (module
    docstring)."""
    robot = robot_from_xml(plan.urdf_xml, plan.robot_name)
    model, data = robot.model, robot.model.createData()
    n = len(plan.time_s)
    weight = np.array([0.0, 0.0, robot.fixed_mass_kg * _G])
    force, moment = np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        pin.rnea(model, data, plan.angle_rad[k], plan.velocity_rad_s[k],
                 plan.acceleration_rad_s2[k])
        pin.forwardKinematics(model, data, plan.angle_rad[k])  # rnea leaves oMi as it was
        wrench = data.oMi[1].act(data.f[1])
        force[k] = wrench.linear + weight
        moment[k] = wrench.angular + np.cross(robot.fixed_com_m, weight)
    stance_ankle = np.tile(np.asarray(model.jointPlacements[1].translation), (n, 1))
    if plan.axis == 0:
        return (_load("feet", force, moment, stance_ankle),)
    stance = plan.joint_names[0].split("_")[0]
    free = "left" if stance == "right" else "right"
    frame = robot.frame_id(f"{free}_foot")
    lift = np.array([0.0, 0.0, stance_ankle[0, 2]])  # the free ankle above its sole point
    sole, ankle = np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        pin.framesForwardKinematics(model, data, plan.angle_rad[k])
        placement = data.oMf[frame]
        sole[k] = placement.translation
        ankle[k] = placement.translation + placement.rotation @ lift
    contact = np.asarray(plan.contact_force_n)
    free_moment = np.cross(sole, contact)
    return (_load(stance, force - contact, moment - free_moment, stance_ankle),
            _load(free, contact, free_moment, ankle))
