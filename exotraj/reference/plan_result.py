"""The result of ``plan_protocol``: a planned exercise, sampled at the protocol's rate.

``exotraj.reference.plan`` fills its arrays from Pinocchio alone (the plan re-checked), so
every number a ``Plan`` reports is the numeric model's; ``zmp_margin_m`` and ``feasible``
check the plan against its own support region.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from exotraj.model import Exoskeleton, Patient
from exotraj.protocol import Protocol
from exotraj.reference.cog_reference import CogReference
from exotraj.reference.joint_plan import JointNodes
from exotraj.reference.seat import SeatPlan

__all__ = ["ZMP_SAMPLING_SLACK_M", "Plan"]

#: The re-sampled plan may cross the NLP's node-wise bounds between nodes by this much [m].
ZMP_SAMPLING_SLACK_M = 2e-3


@dataclass(frozen=True, slots=True)
class Plan:
    """A planned exercise, sampled at the protocol's rate; arrays (n_samples, ...).

    angle_rad, velocity_rad_s, acceleration_rad_s2: joint references; torque_nm: the motor
    torques that realise them (inverse dynamics + joint damping - the free foot's contact
    force); com_m: whole-body COG (x, y, z) [m] and zmp_m: ZMP of the whole ground reaction on
    the floor (x, y) [m], both from Pinocchio; hip_position_m: the hip centre (frontal: the
    stance hip) [m]; pelvis_attitude_rad: the trunk/pelvis pitch about +y and roll about +x;
    foot_m: the free foot's sole (frontal; zeros otherwise) [m]; double_stance: (n,) bool;
    cog: the cart-table COG/ZMP reference along the plane's axis; support_lower_m /
    support_upper_m: the ZMP region along x and y at each sample [m] (seated: the combined
    support of seat and feet); seat: the chair's forces, the feet's ZMP and seat-off (None
    without a chair; then contact_force_n is the free foot's, else the seat's); exoskeleton: the
    device it was planned for, whose limits it keeps (and its files hold).
    """

    protocol: Protocol
    patient: Patient
    urdf_xml: str
    robot_name: str
    time_s: np.ndarray
    joint_names: tuple[str, ...]
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray
    torque_nm: np.ndarray
    com_m: np.ndarray
    zmp_m: np.ndarray
    hip_position_m: np.ndarray
    pelvis_attitude_rad: np.ndarray
    foot_m: np.ndarray
    contact_force_n: np.ndarray
    double_stance: np.ndarray
    cog: CogReference
    support_lower_m: np.ndarray
    support_upper_m: np.ndarray
    nodes: JointNodes
    timings_s: tuple[tuple[str, float], ...]
    notes: tuple[str, ...] = ()
    seat: SeatPlan | None = None
    exoskeleton: Exoskeleton = field(default_factory=Exoskeleton)

    @property
    def axis(self) -> int:
        """0 (x) for sagittal exercises, 1 (y) for frontal ones."""
        return 1 if self.protocol.plane == "frontal" else 0

    @property
    def support_m(self) -> tuple[float, float]:
        """The widest ZMP region along the plane's axis over the plan [m]."""
        return (float(self.support_lower_m[:, self.axis].min()),
                float(self.support_upper_m[:, self.axis].max()))

    @property
    def zmp_margin_m(self) -> float:
        """Smallest distance of the ZMP to the edge of its region, x and y [m] (< 0: out)."""
        lo = self.zmp_m - self.support_lower_m
        hi = self.support_upper_m - self.zmp_m
        return float(min(np.min(lo), np.min(hi)))

    @property
    def feasible(self) -> bool:
        return self.zmp_margin_m >= -ZMP_SAMPLING_SLACK_M

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1])
