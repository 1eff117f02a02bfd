"""The plan's numbers from Pinocchio alone, sample by sample: what ``exotraj plan`` reports and
writes (torques, COG, ZMP, hip and free-foot positions, the pelvis attitude), recomputed from
the sampled joint trajectories and contact forces by RNEA and forward kinematics, so that
every reported number comes from the numeric model and not from the NLP's CasADi expressions."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from exotraj.model.robot import Robot
from exotraj.model.seat import SEAT_CONTACT_FRAME

__all__ = ["pinocchio_arrays"]


def pinocchio_arrays(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, contact: np.ndarray,
            free_foot: str | None, seat: bool = False) -> dict[str, np.ndarray]:
    """Torques, COG, ZMP (of the whole ground reaction: seated, feet and seat), hip and
    free-foot positions from Pinocchio alone; the contact force acts at the free foot or, with
    a ``seat``, at the seat's contact on the thighs."""
    n_out = q.shape[0]
    data = robot.model.createData()
    out = {"torque": np.empty_like(q), "com": np.empty((n_out, 3)), "zmp": np.empty((n_out, 2)),
           "hip": np.zeros((n_out, 3)), "foot": np.zeros((n_out, 3)),
           "pelvis_attitude": np.zeros((n_out, 2))}
    # The pelvis: the hip joint (sagittal) or the stance hip (frontal, the "pelvis" link).
    hip_joint = (robot.model.getJointId("hip_pitch") if "hip_pitch" in robot.joint_names
                 else robot.model.frames[robot.frame_id("pelvis")].parentJoint)
    foot_id = robot.frame_id(free_foot or SEAT_CONTACT_FRAME) if free_foot or seat else None
    weight = np.array([0.0, 0.0, robot.fixed_mass_kg * 9.81])
    for k in range(n_out):
        tau = pin.rnea(robot.model, data, q[k], v[k], a[k]) + robot.damping_nms_rad * v[k]
        pin.forwardKinematics(robot.model, data, q[k])
        if foot_id is not None:
            pin.computeJointJacobians(robot.model, data, q[k])
            pin.updateFramePlacements(robot.model, data)
            jac = pin.getFrameJacobian(robot.model, data, foot_id,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            tau = tau - jac.T @ contact[k]
            out["foot"][k] = data.oMf[foot_id].translation if free_foot else 0.0
        out["torque"][k] = tau
        wrench = data.oMi[1].act(data.f[1])
        force = wrench.linear + weight
        moment = wrench.angular + np.cross(robot.fixed_com_m, weight)
        out["zmp"][k] = (-moment[1] / force[2], moment[0] / force[2])
        out["com"][k] = robot.com(q[k], data)
        out["hip"][k] = data.oMi[hip_joint].translation
        rot = data.oMi[hip_joint].rotation
        out["pelvis_attitude"][k] = (np.arctan2(rot[0, 2], rot[2, 2]),
                                     np.arctan2(rot[2, 1], rot[1, 1]))
    return out
