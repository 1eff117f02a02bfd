"""The ground holding the feet: a 6-D contact per stance foot, made and released at will.

Each stance sole is held by a ``pin.RigidConstraintModel`` ``CONTACT_6D`` (position and
orientation, LOCAL frame: the wrench is the ground's on the sole, at the sole point, in the
sole's axes), anchored where the sole is when the contact is made (a foot set down is held
there). Forward dynamics with contacts is ``pin.constraintDynamics`` (the exact KKT solution,
proximal ``mu`` > 0 as pin 4.1 needs, Baumgarte drift correction set); with no contact, the
device flies (``pin.aba``). Seated, the middle of the thighs' seat points is held along x and
z (the sagittal model's one seat point, its force shared by the thighs; the chair gives no
sideways hold; holding each thigh's point would repeat rows through the rigid pelvis) and the
exact KKT system is solved directly (Pinocchio has no 2-D contact).

``GroundWrench`` is what the contacts carry at one instant: per stance foot the wrench and its
centre of pressure, and the whole reaction's ZMP on the floor (x, y) [m]: the point of the
plane z = 0 about which the ground's moment has no horizontal part.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.model.spatial.device import SpatialDevice

__all__ = ["BAUMGARTE_KD", "BAUMGARTE_KP", "CONTACT_MU", "FootContacts", "GroundWrench"]

#: Proximal regularisation of the contact solver (> 0: 0 gives NaN in pin 4.1); the contact
#: rows are independent (two feet: 12 of 16 DOF), so the solution is exact to ~1e-10 relative.
CONTACT_MU = 1e-12
#: Baumgarte drift correction [1/s^2], [1/s]: critically damped at 10 rad/s, as the frontal
#: model's contact (``exotraj.model.frontal.dynamics``).
BAUMGARTE_KP = 100.0
BAUMGARTE_KD = 20.0


@dataclass(frozen=True, slots=True)
class GroundWrench:
    """The ground's reaction: ``wrench`` side -> [force (3) [N], moment (3) [N m]] in world
    axes at the world origin; ``cop_m`` side -> that foot's centre of pressure (x, y) [m];
    ``zmp_m``: the whole reaction's ZMP (x, y) [m]; ``force_n``: its force [N]."""

    wrench: dict[str, np.ndarray]
    cop_m: dict[str, np.ndarray]
    zmp_m: np.ndarray
    force_n: np.ndarray


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


class FootContacts:
    """The stance feet's 6-D contacts of one ``SpatialDevice`` (module docstring)."""

    def __init__(self, device: SpatialDevice) -> None:
        self.device = device
        self.model = device.model
        self.data = self.model.createData()
        self._kinematics = self.model.createData()  # for the kinematics between solves
        self.sides: tuple[str, ...] = ()
        self._cmodels: list[pin.RigidConstraintModel] = []
        self._cdatas: list[pin.RigidConstraintData] = []
        self._prox = pin.ProximalSettings(1e-14, CONTACT_MU, 3)
        self.anchors: dict[str, pin.SE3] = {}
        self.seated = False
        self._lambda = np.zeros(0)
        self._seat_anchor: np.ndarray | None = None

    def hold(self, sides: Iterable[str], q: np.ndarray, seated: bool = False) -> None:
        """Hold ``sides``' soles where they are at ``q`` (a sole already held keeps its anchor),
        release the others; ``seated``: the thighs' seat points held too (along x and z,
        where they are, ``SpatialDevice.seat_frames``)."""
        sides = tuple(sides)
        anchors = {}
        for side in sides:
            anchors[side] = self.anchors.get(side) or self.device.sole_placement(q, side)
        self.anchors = anchors
        self.sides = sides
        self._cmodels = [self._constraint(side, anchors[side]) for side in sides]
        self.seated = seated and bool(self.device.seat_frames)
        if self.seated and self._seat_anchor is None:
            self._seat_anchor = np.mean(list(self.seat_points_m(q).values()), axis=0)
        elif not self.seated:
            self._seat_anchor = None
        self._cdatas = [c.createData() for c in self._cmodels]
        if self._cmodels:
            pin.initConstraintDynamics(self.model, self.data, self._cmodels, self._cdatas)

    def seat_forces_n(self) -> dict[str, np.ndarray]:
        """The seat's force on each thigh (world axes) [N] of the last ``acceleration``."""
        if not self.seated:
            return {}
        total = self.seat_force_n()
        return {side: total / len(self.device.seat_frames) for side in self.device.seat_frames}

    def seat_force_n(self) -> np.ndarray:
        """The seat's force on the thighs (world axes, both thighs) [N] of the last
        ``acceleration`` (zero when not seated)."""
        if not self.seated:
            return np.zeros(3)
        seat = self._lambda[6 * len(self.sides):]  # [x, z] of the thighs' middle
        return np.array([seat[0], 0.0, seat[1]])

    def _constraint(self, side: str, anchor: pin.SE3) -> pin.RigidConstraintModel:
        frame = self.model.frames[self.device.sole_frames[side]]
        cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_6D, self.model, frame.parentJoint,
                                      frame.placement, 0, anchor, pin.ReferenceFrame.LOCAL)
        gains = cm.m_baumgarte_parameters
        gains.Kp, gains.Kd = BAUMGARTE_KP, BAUMGARTE_KD
        cm.m_baumgarte_parameters = gains
        return cm

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """The accelerations [m/s^2, rad/s^2] (nv) under the generalized forces ``tau`` (nv;
        the pelvis's six are zero: it is not actuated) with the held feet still."""
        if self.seated:
            return self._seated_acceleration(q, v, tau)
        if not self._cmodels:
            return np.array(pin.aba(self.model, self.data, q, v, tau))
        return np.array(pin.constraintDynamics(self.model, self.data, q, v, tau, self._cmodels,
                                               self._cdatas, self._prox))

    def _rows(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Seated: the held rows' Jacobian J and their acceleration target -J'v - Baumgarte
        (soles 6-D LOCAL, seat points x and z in world axes)."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jacs, targets = [], []
        for side in self.sides:
            frame = self.device.sole_frames[side]
            jac = pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL)
            drift = pin.getFrameAcceleration(model, data, frame, pin.ReferenceFrame.LOCAL)
            error = pin.log6(self.anchors[side].actInv(data.oMf[frame])).vector
            jacs.append(jac)
            targets.append(-drift.vector - BAUMGARTE_KP * error - BAUMGARTE_KD * (jac @ v))
        frames = list(self.device.seat_frames.values())
        share = 1.0 / len(frames)
        jac = share * np.sum([pin.getFrameJacobian(model, data, f,
                                                   pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[[0, 2]]
                              for f in frames], axis=0)
        drift = share * np.sum([pin.getFrameClassicalAcceleration(
            model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear[[0, 2]]
            for f in frames], axis=0)
        middle = np.mean([data.oMf[f].translation for f in frames], axis=0)
        anchor = middle if self._seat_anchor is None else self._seat_anchor
        error = (middle - anchor)[[0, 2]]
        jacs.append(jac)
        targets.append(-drift - BAUMGARTE_KP * error - BAUMGARTE_KD * (jac @ v))
        return np.vstack(jacs), np.concatenate(targets)

    def _seated_acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray
                             ) -> np.ndarray:
        """Seated: the exact KKT system [[M, -J^T], [J, 0]] [a; f] = [tau - h; target], the
        least-norm forces where rows are (near-)dependent."""
        model, data = self.model, self.data
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        h = pin.nonLinearEffects(model, data, q, v)
        jac, target = self._rows(q, v)
        n, m = model.nv, jac.shape[0]
        kkt = np.zeros((n + m, n + m))
        kkt[:n, :n], kkt[:n, n:], kkt[n:, :n] = mass, -jac.T, jac
        # least squares: the soles' rows are near-dependent (the legs have no yaw joint), a
        # plain solve of the near-singular system loses the forces' balance (measured)
        sol = np.linalg.lstsq(kkt, np.concatenate([tau - h, target]), rcond=1e-12)[0]
        self._lambda = sol[n:]
        return sol[:n]

    def local_wrenches(self) -> dict[str, np.ndarray]:
        """The last ``acceleration``'s contact wrenches, each in its sole's LOCAL frame."""
        lam = self._lambda if self.seated else np.array(self.data.lambda_c)
        return {side: lam[6 * i:6 * i + 6] for i, side in enumerate(self.sides)}

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The held rows' Jacobian at ``q`` (6 per sole LOCAL, 3 per seat point world axes)."""
        rows = [pin.computeFrameJacobian(self.model, self.data, q, self.device.sole_frames[s],
                                         pin.ReferenceFrame.LOCAL) for s in self.sides]
        if self.seated:
            frames = list(self.device.seat_frames.values())
            rows.append(np.mean([pin.computeFrameJacobian(
                self.model, self.data, q, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[[0, 2]]
                for f in frames], axis=0))
        return np.vstack(rows) if rows else np.zeros((0, self.model.nv))

    def seat_points_m(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """The thighs' seat points at ``q`` (world) [m]."""
        data = self._kinematics
        pin.framesForwardKinematics(self.model, data, q)
        return {side: np.array(data.oMf[f].translation)
                for side, f in self.device.seat_frames.items()}

    def ground_wrench(self, q: np.ndarray) -> GroundWrench:
        """The ground's reaction after ``acceleration`` at ``q`` (module docstring)."""
        wrench, cop = {}, {}
        total_f, total_m = np.zeros(3), np.zeros(3)
        for side, local in self.local_wrenches().items():
            placement = self.device.sole_placement(q, side, self.data)
            rot = placement.rotation
            force, moment = rot @ local[:3], rot @ local[3:]
            point = placement.translation
            fz = local[2] if abs(local[2]) > 1e-9 else 1e-9
            cop[side] = (point + rot @ np.array([-local[4] / fz, local[3] / fz, 0.0]))[:2]
            wrench[side] = np.concatenate([force, moment + _cross(point, force)])
            total_f += force
            total_m += wrench[side][3:]
        fz = total_f[2] if abs(total_f[2]) > 1e-9 else 1e-9
        return GroundWrench(wrench, cop, np.array([-total_m[1] / fz, total_m[0] / fz]), total_f)
