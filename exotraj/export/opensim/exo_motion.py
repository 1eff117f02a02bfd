"""A motion of exotraj's model, as the OpenSim export needs it: segments, feet, ground reactions.

``ExoMotion`` holds, per sample, the world orientation of exotraj's links (Pinocchio's forward
kinematics of the plan's or the run's own URDF, so its signs and joint order are the model's),
the free foot's position, which feet stand on their footplates, and each foot's ground reaction
(force, centre of pressure, free moment about the vertical) in exotraj's frame (x forward, y
left, z up; origin on the floor under the ankle axis, frontal: midway between the ankles).

The ground reaction is what the footplates' force sensors see: the whole patient +
exoskeleton, the footplate-fixed bodies included (at rest it sums to the total mass times g).
Sagittal models pair the legs: each foot carries half, at the ZMP. Frontal: the free foot's
contact force acts at its sole point; the stance foot carries the rest, at the centre of
pressure that balances the moment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.model import Robot, robot_from_xml

__all__ = ["GRAVITY_M_S2", "ExoMotion", "SIDES", "exo_motion"]

GRAVITY_M_S2 = 9.81
#: Feet in the order of every per-foot array: right, left.
SIDES = ("right", "left")


@dataclass(frozen=True, slots=True)
class ExoMotion:
    """n samples of exotraj's motion (module docstring). rotation: link -> (n, 3, 3) in world;
    foot_m (n, 2, 3): each foot's sole point [m]; planted (n, 2) bool; force_n (n, 2, 3) [N],
    cop_m (n, 2, 3) [m] (z = 0) and free_moment_nm (n, 2) [N m] per foot; total_mass_kg."""

    label: str
    time_s: np.ndarray
    rotation: dict[str, np.ndarray]
    foot_m: np.ndarray
    planted: np.ndarray
    force_n: np.ndarray
    cop_m: np.ndarray
    free_moment_nm: np.ndarray
    total_mass_kg: float


def _foot_frames(robot: Robot) -> tuple[str, str]:
    names = {f.name for f in robot.model.frames}
    if "feet" in names:
        return "feet", "feet"
    return "right_foot", "left_foot"


def _wrenches(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """Total ground force (n, 3) [N] and moment about the world origin (n, 3) [N m], link
    rotations and foot points (n, 2, 3), from Pinocchio's RNEA of the free-floating-free model
    (the welded bodies' weight added)."""
    n = q.shape[0]
    data = robot.model.createData()
    links = [f for f in robot.model.frames if f.type == pin.FrameType.BODY]
    rotation = {f.name: np.empty((n, 3, 3)) for f in links}
    feet = _foot_frames(robot)
    foot_ids = [robot.frame_id(f) for f in feet]
    force, moment, foot = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 2, 3))
    weight = np.array([0.0, 0.0, robot.fixed_mass_kg * GRAVITY_M_S2])
    for k in range(n):
        pin.rnea(robot.model, data, q[k], v[k], a[k])
        pin.forwardKinematics(robot.model, data, q[k])
        pin.updateFramePlacements(robot.model, data)
        wrench = data.oMi[1].act(data.f[1])
        force[k] = wrench.linear + weight
        moment[k] = wrench.angular + np.cross(robot.fixed_com_m, weight)
        for f in links:
            rotation[f.name][k] = data.oMf[robot.frame_id(f.name)].rotation
        foot[k] = [data.oMf[i].translation for i in foot_ids]
    return force, moment, rotation, foot


def _cop(force: np.ndarray, moment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre of pressure on the floor (n, 3) and free moment about the vertical (n,) of a
    ground reaction (force, moment about the world origin)."""
    fz = np.where(np.abs(force[:, 2]) > 1e-9, force[:, 2], np.inf)
    cop = np.column_stack([-moment[:, 1] / fz, moment[:, 0] / fz, np.zeros(len(fz))])
    free = moment[:, 2] - (cop[:, 0] * force[:, 1] - cop[:, 1] * force[:, 0])
    return cop, free


def exo_motion(label: str, urdf_xml: str, robot_name: str, time_s: np.ndarray,
               angle_rad: np.ndarray, velocity_rad_s: np.ndarray,
               acceleration_rad_s2: np.ndarray, free_contact_n: np.ndarray | None = None,
               stance: str | None = None, double_stance: np.ndarray | None = None
               ) -> ExoMotion:
    """The ``ExoMotion`` of joint trajectories (n, n_joints) on the URDF ``urdf_xml``.

    Frontal models: ``stance`` ("right"/"left"), ``double_stance`` (n,) and the free foot's
    contact force ``free_contact_n`` (n, 3) [N] (from the plan or the run); sagittal: both feet
    always planted, each carrying half."""
    robot = robot_from_xml(urdf_xml, robot_name)
    n = len(time_s)
    force, moment, rotation, foot = _wrenches(robot, angle_rad, velocity_rad_s,
                                              acceleration_rad_s2)
    forces, cops, free = np.zeros((n, 2, 3)), np.zeros((n, 2, 3)), np.zeros((n, 2))
    planted = np.ones((n, 2), dtype=bool)
    if stance is None:
        cop, free_total = _cop(force, moment)
        for i in range(2):
            forces[:, i], cops[:, i], free[:, i] = 0.5 * force, cop, 0.5 * free_total
    else:
        s, f = SIDES.index(stance), 1 - SIDES.index(stance)
        contact = np.zeros((n, 3)) if free_contact_n is None else np.asarray(free_contact_n)
        planted[:, f] = np.asarray(double_stance, dtype=bool)
        forces[:, f], cops[:, f] = contact, foot[:, f] * [1.0, 1.0, 0.0]
        stance_force = force - contact
        stance_moment = moment - np.cross(cops[:, f], contact)
        forces[:, s] = stance_force
        cops[:, s], free[:, s] = _cop(stance_force, stance_moment)
        cops[:, f] = np.where(np.abs(contact[:, 2:]) > 1e-9, cops[:, f], foot[:, f] * [1, 1, 0])
    return ExoMotion(label, np.asarray(time_s, dtype=float), rotation, foot, planted, forces,
                     cops, free, robot.total_mass_kg)
