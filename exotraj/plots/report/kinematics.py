"""The stick figure's points from the model's forward kinematics (Pinocchio frames).

Every point is a frame of the plan's robot placed by ``pinocchio.framesForwardKinematics`` at
the run's joint angles; only the heel/toe of the plates (the footplate's size) and the head
(a fixed distance along the trunk) are added. Coordinates are the model's world frame: x
forward, y left, z up, origin on the floor under the ankle axis (frontal: midway between the
ankles) [m].
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from exotraj.model import Robot

__all__ = ["HEAD_RADIUS_M", "figure_chains", "stick_points"]

#: Radius of the drawn head [m]; its centre sits this far beyond the shoulder frame, along the
#: trunk. A drawing aid only: the HAT segment of the model ends at the shoulder.
HEAD_RADIUS_M = 0.11


def _frames(robot: Robot) -> dict[str, str]:
    """Figure point -> frame name of ``robot`` (sagittal, or frontal with either stance)."""
    if robot.model.existFrame("shoulder"):
        return {"ankle": "shanks", "knee": "thighs", "hip": "trunk", "shoulder": "shoulder"}
    stance = "right" if robot.model.existFrame("right_leg") else "left"
    free = "left" if stance == "right" else "right"
    return {"stance_ankle": f"{stance}_leg", "stance_hip": "pelvis",
            "free_hip": f"{free}_hip", "free_knee": f"{free}_shank",
            "free_sole": f"{free}_foot"}


def figure_chains(sagittal: bool) -> tuple[tuple[str, ...], ...]:
    """The polylines of the figure, each a sequence of point names (``stick_points``' keys)."""
    if sagittal:
        return (("ankle", "knee", "hip", "shoulder"),)
    return (("stance_ankle", "stance_hip", "free_hip", "free_knee", "free_sole"),
            ("mid_hip", "shoulder"))


def stick_points(robot: Robot, angle_rad: np.ndarray, trunk_length_m: float
                 ) -> dict[str, np.ndarray]:
    """Point name -> (n_samples, 3) world positions [m] at joint angles ``angle_rad``
    (n_samples, n_joints in ``robot.joint_names`` order); ``trunk_length_m``: hip centre to
    shoulder [m] (frontal: drawn from midway between the hips, as the model's HAT)."""
    frames = _frames(robot)
    ids = {point: robot.frame_id(frame) for point, frame in frames.items()}
    data = robot.model.createData()
    out = {point: np.empty((angle_rad.shape[0], 3)) for point in frames}
    sagittal = "shoulder" in frames
    if not sagittal:
        out["mid_hip"] = np.empty((angle_rad.shape[0], 3))
        out["shoulder"] = np.empty((angle_rad.shape[0], 3))
    out["head"] = np.empty((angle_rad.shape[0], 3))
    for i, q in enumerate(np.asarray(angle_rad, dtype=float)):
        pin.framesForwardKinematics(robot.model, data, q)
        for point, fid in ids.items():
            out[point][i] = data.oMf[fid].translation
        if not sagittal:
            mid = 0.5 * (out["stance_hip"][i] + out["free_hip"][i])
            up = data.oMf[ids["stance_hip"]].rotation[:, 2]
            out["mid_hip"][i] = mid
            out["shoulder"][i] = mid + trunk_length_m * up
        trunk = out["shoulder"][i] - (out["hip"][i] if sagittal else out["mid_hip"][i])
        out["head"][i] = out["shoulder"][i] + HEAD_RADIUS_M * trunk / np.linalg.norm(trunk)
    return out
