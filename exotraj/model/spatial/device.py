"""The device as built, free in space: ``exotraj_device.urdf`` on a free-flyer pelvis.

``SpatialDevice`` is the device URDF (``exotraj.model.device_urdf``: both legs, ten joints)
loaded by Pinocchio with a free-flyer root joint at the pelvis (mid-hip point), so that no body
is welded to the ground: the ground holds the feet through contacts (``exotraj.model.spatial
.contact``). Each foot gets a ``<side>_sole`` frame on the floor under its ankle (the footplate's
sole, ``ankle_height_m`` below the ankle centre), where the 6-D contact acts.

Configuration: q = [pelvis position (3) [m], pelvis quaternion (x, y, z, w), ten joint angles
[rad]] (nq = 17); velocity v = [pelvis twist in the pelvis frame (6), ten joint rates] (nv =
16). World frame as in the exercise models: x forward, y left, z up, the origin on the floor
midway between the ankles (the frontal models' origin; its x is the sagittal model's ankle
line).

``Asymmetry`` makes a patient whose legs differ: one leg's links (hip housing, thigh, shank,
ankle yoke, foot) heavier by a factor (their inertias scaled), and one shank shorter (its ankle
joint moved up the leg's line; the shank's COM and the bodies below move with it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.errors import ModelError
from exotraj.model.device_urdf import DEVICE_JOINT_NAMES, DEVICE_SIDES, build_device_urdf
from exotraj.model.exoskeleton import Exoskeleton
from exotraj.model.patient import Patient
from exotraj.model.seat import SEAT_CONTACT_DEPTH_FRACTION

__all__ = ["BASE_NQ", "BASE_NV", "Asymmetry", "SpatialDevice", "build_spatial_device"]

#: The free-flyer's share of q (position + quaternion) and of v (a twist).
BASE_NQ = 7
BASE_NV = 6
_LEG_LINKS = ("hip", "thigh", "shank", "ankle", "foot")


@dataclass(frozen=True, slots=True)
class Asymmetry:
    """How the legs differ: ``heavier_side``'s leg links weigh ``mass_factor`` times the
    symmetric patient's; ``shorter_side``'s shank is ``shorter_m`` shorter [m]."""

    heavier_side: str = "left"
    mass_factor: float = 1.0
    shorter_side: str = "left"
    shorter_m: float = 0.0

    def __post_init__(self) -> None:
        for side in (self.heavier_side, self.shorter_side):
            if side not in DEVICE_SIDES:
                raise ModelError(f"Asymmetry: side {side!r}: expected left or right")
        if not 0.5 <= self.mass_factor <= 2.0:
            raise ModelError(f"Asymmetry.mass_factor = {self.mass_factor}: expected 0.5..2")
        if not 0.0 <= self.shorter_m <= 0.05:
            raise ModelError(f"Asymmetry.shorter_m = {self.shorter_m} m: expected 0..0.05 m")


@dataclass(frozen=True, slots=True)
class SpatialDevice:
    """The free-flying device (module docstring).

    joint_names: the ten joints in q order (``DEVICE_JOINT_NAMES``); max_torque_nm: one motor
    per joint [N m]; damping_nms_rad [N m s/rad]; lower_rad/upper_rad: ranges [rad];
    sole_frames: side -> the Pinocchio frame id of its sole; ankle_separation_m: the footplates'
    ankle distance [m]; total_mass_kg [kg]; seat_frames: side -> the frame on that thigh where
    a chair's seat touches it (the sagittal model's ``seat_contact``, on each thigh).
    """

    model: pin.Model
    joint_names: tuple[str, ...]
    max_torque_nm: np.ndarray
    damping_nms_rad: np.ndarray
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    sole_frames: dict[str, int]
    ankle_separation_m: float
    total_mass_kg: float
    seat_frames: dict[str, int]

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    def joint(self, name: str) -> int:
        """The index of joint ``name`` among the ten joints (add BASE_NQ / BASE_NV for q / v)."""
        try:
            return self.joint_names.index(name)
        except ValueError as err:
            raise ModelError(f"no device joint {name!r}; joints are "
                             f"{', '.join(self.joint_names)}") from err

    def sole_home_m(self, side: str) -> np.ndarray:
        """Where ``side``'s sole stands in the home posture: on the floor under its ankle [m]."""
        sign = 1.0 if side == "left" else -1.0
        return np.array([0.0, sign * 0.5 * self.ankle_separation_m, 0.0])

    def sole_placement(self, q: np.ndarray, side: str,
                       data: pin.Data | None = None) -> pin.SE3:
        """The world placement of ``side``'s sole frame at ``q``."""
        data = data or self.model.createData()
        pin.forwardKinematics(self.model, data, q)
        return pin.updateFramePlacement(self.model, data, self.sole_frames[side]).copy()

    def place(self, joints_rad: np.ndarray, side: str = "left",
              sole: pin.SE3 | None = None) -> np.ndarray:
        """The configuration with the ten ``joints_rad`` [rad] whose pelvis is placed so that
        ``side``'s sole is at ``sole`` (default: flat at its home point)."""
        sole = sole if sole is not None else pin.SE3(np.eye(3), self.sole_home_m(side))
        q = pin.neutral(self.model)
        q[BASE_NQ:] = joints_rad
        in_pelvis = self.sole_placement(q, side)  # the base is at the identity in neutral
        base = sole * in_pelvis.inverse()
        q[:BASE_NQ] = pin.SE3ToXYZQUAT(base)
        return q

    def start_posture(self, joints_rad: np.ndarray, side: str = "left",
                      iterations: int = 20, com_y_m: float | None = None) -> np.ndarray:
        """The configuration nearest ``joints_rad`` [rad] with both soles flat at their home
        (``side``'s placed exactly, the other's reached by least-norm Newton steps on the
        joints): equal legs stand on ``joints_rad``; unequal ones need the rolls or a knee
        to give. ``com_y_m``: the whole COG's y [m] held too (one more row; None: free)."""
        other = "right" if side == "left" else "left"
        goal = pin.SE3(np.eye(3), self.sole_home_m(other))
        joints = np.array(joints_rad, dtype=float)
        data = self.model.createData()
        for _ in range(iterations):
            q = self.place(joints, side)
            error = pin.log6(goal.actInv(self.sole_placement(q, other))).vector
            jac = pin.computeFrameJacobian(self.model, data, q, self.sole_frames[other],
                                           pin.ReferenceFrame.LOCAL)
            basis = self.held_basis(q, side)
            step = jac @ basis
            if com_y_m is not None:
                error = np.append(error, self.com(q, data)[1] - com_y_m)
                row = pin.jacobianCenterOfMass(self.model, data, q)[1] @ basis
                step = np.vstack([step, row])
            if np.abs(error).max() < 1e-12:
                break
            joints = joints - np.linalg.pinv(step, rcond=1e-9) @ error
        return self.place(joints, side)

    def held_velocity(self, q: np.ndarray, joint_rates: np.ndarray, side: str,
                      data: pin.Data | None = None) -> np.ndarray:
        """The velocity with the ten ``joint_rates`` [rad/s] whose pelvis twist keeps
        ``side``'s sole still."""
        basis = self.held_basis(q, side, data)
        return basis @ np.asarray(joint_rates, dtype=float)

    def held_basis(self, q: np.ndarray, side: str, data: pin.Data | None = None) -> np.ndarray:
        """N (nv x 10): v = N qdot is the velocity of joint rates qdot with ``side``'s sole
        still (the pelvis twist -J_base^-1 J_joints qdot of the sole's LOCAL Jacobian)."""
        data = data or self.model.createData()
        jac = pin.computeFrameJacobian(self.model, data, q, self.sole_frames[side],
                                       pin.ReferenceFrame.LOCAL)
        basis = np.zeros((self.nv, self.nv - BASE_NV))
        basis[:BASE_NV] = -np.linalg.solve(jac[:, :BASE_NV], jac[:, BASE_NV:])
        basis[BASE_NV:] = np.eye(self.nv - BASE_NV)
        return basis

    def com(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """The whole-body COG [m] (no body is welded: Pinocchio's is the whole body's)."""
        return np.array(pin.centerOfMass(self.model, data or self.model.createData(), q))


def _scale_leg(model: pin.Model, side: str, factor: float) -> None:
    for link in _LEG_LINKS:
        body = model.frames[model.getFrameId(f"{side}_{link}")]
        joint = body.parentJoint
        # each leg link is the only body of its joint (the device's chain is one link a joint)
        inertia = model.inertias[joint]
        model.inertias[joint] = pin.Inertia(factor * inertia.mass, inertia.lever,
                                            factor * inertia.inertia)


def _shorten_shank(model: pin.Model, side: str, shorter_m: float) -> None:
    ankle = model.getJointId(f"{side}_ankle_pitch")
    placement = model.jointPlacements[ankle]
    along = placement.translation / np.linalg.norm(placement.translation)
    model.jointPlacements[ankle] = pin.SE3(placement.rotation,
                                           placement.translation - shorter_m * along)


def build_spatial_device(patient: Patient | None = None, exo: Exoskeleton | None = None,
                         asymmetry: Asymmetry | None = None) -> SpatialDevice:
    """The free-flying device worn by ``patient`` (module docstring)."""
    patient = patient or Patient()
    exo = exo or Exoskeleton()
    body = patient.segments()
    try:
        model = pin.buildModelFromXML(build_device_urdf(body, exo).xml,
                                      pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as err:
        raise ModelError(f"the device URDF: Pinocchio cannot load it: {err}") from err
    if asymmetry is not None:
        _scale_leg(model, asymmetry.heavier_side, asymmetry.mass_factor)
        if asymmetry.shorter_m > 0.0:
            _shorten_shank(model, asymmetry.shorter_side, asymmetry.shorter_m)
    soles = {}
    for side in DEVICE_SIDES:
        foot = model.frames[model.getFrameId(f"{side}_foot")]
        placement = foot.placement * pin.SE3(np.eye(3), np.array([0, 0, -body.ankle_height_m]))
        soles[side] = model.addFrame(pin.Frame(f"{side}_sole", foot.parentJoint,
                                               model.getFrameId(f"{side}_foot"), placement,
                                               pin.FrameType.OP_FRAME))
    seats = {}
    for side in DEVICE_SIDES:
        thigh = model.frames[model.getFrameId(f"{side}_thigh")]
        # the sagittal model's seat_contact: SEAT_CONTACT_DEPTH_FRACTION of the thigh behind
        # the thigh's axis at the hip (``exotraj.model.seat.seat_contact_offset_m``)
        behind = np.array([-SEAT_CONTACT_DEPTH_FRACTION * body.thigh.length_m, 0.0, 0.0])
        seats[side] = model.addFrame(pin.Frame(f"{side}_seat_contact", thigh.parentJoint,
                                               model.getFrameId(f"{side}_thigh"),
                                               thigh.placement * pin.SE3(np.eye(3), behind),
                                               pin.FrameType.OP_FRAME))
    names = tuple(model.names[2:])
    if names != DEVICE_JOINT_NAMES:
        raise ModelError(f"the device URDF's joints {names}: expected {DEVICE_JOINT_NAMES}")
    return SpatialDevice(
        model=model, joint_names=names,
        max_torque_nm=np.array(model.effortLimit[BASE_NV:]),
        damping_nms_rad=np.array(model.damping[BASE_NV:]),
        lower_rad=np.array(model.lowerPositionLimit[BASE_NQ:]),
        upper_rad=np.array(model.upperPositionLimit[BASE_NQ:]),
        sole_frames=soles, ankle_separation_m=exo.footplate.ankle_separation_m,
        total_mass_kg=float(sum(model.inertias[i].mass for i in range(model.njoints))),
        seat_frames=seats,
    )
