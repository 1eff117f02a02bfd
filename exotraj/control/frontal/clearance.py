"""The free foot's clearance floor of the designed frontal loop, made by the free leg's pitch.

The design (Fig. 12) lifts the free foot with the hip rolls through a right-half-plane zero
(~3.1 rad/s: the body leans the wrong way first), so any floor under the foot's height
reference that it is given to track first dips the foot (``frontal_designed``: 5.7 mm for
the base's 4 mm floor blended in over 0.5 s). The held joints (free hip pitch, knee) lift
the foot without that zero: a fold hip +phi, knee -2 phi keeps the foot under the hip and
raises it by L (1 - cos phi) (L the free leg's hip-to-sole length, measured on the model),
moving the body's COG sideways only by the second-order change of the free leg's lateral
lever (it is a pitch, the roll balance sees it only through the roll posture's
cos/sin). So the floor is made there: ``LegClearance.fold_rad(z)`` is the fold whose rise is
the smooth floor ``frontal_control.floor_lift_m(z, c)`` under a foot height z, c =
``CLEARANCE_M``, the rise faded in over ``CLEARANCE_BLEND_S`` after the lift-off and out as
the planned touchdown nears; no fold above a 2 c lift (the plan's lifts are reached
unchanged). ``frontal_designed`` folds for the larger of two floors: under the planned height
(plan + the design's admittance offset) and under the height the measured rolls give
(``unfolded_height_m``; the swing after a push, measured: the foot 5 cm below the plan). The
fold is a reference of the held joints' own loops (``frontal_designed``) with its static
gravity torque as feedforward.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from exotraj.control.frontal.reference import floor_lift_m, smoothstep

__all__ = [
    "CLEARANCE_BLEND_S",
    "CLEARANCE_M",
    "FOLD_JOINTS",
    "LegClearance",
]

#: The floor's height above the ground [m]: 1 cm, twice the base's 4 mm plus: the hips' EMG
#: tone through the design's admittance moves the foot by ~5 mm (0.5 N m over k_o = 150 N m/rad
#: at a 0.9 m leg: 3 mm std; measured a 0.5 mm touchdown without a floor).
CLEARANCE_M = 0.01
#: Blend-in after the lift-off and blend-out before the planned touchdown [s].
CLEARANCE_BLEND_S = 0.3
#: The free hip pitch and knee pitch in the frontal model, and the fold's direction on them.
FOLD_JOINTS = (3, 4)
FOLD_DIRECTION = np.array([1.0, -2.0])
#: The fold used to measure the leg's rise per fold [rad].
_MEASURE_FOLD_RAD = 0.1


class LegClearance:
    """The fold of the free leg that keeps its foot at the clearance floor (module docstring).
    ``dyn``: the frontal dynamics (its model, free foot frame); ``q0``: a posture to measure
    the leg's rise per fold at (straight free leg)."""

    def __init__(self, dyn, q0: np.ndarray) -> None:
        self.dyn = dyn
        q = np.array(q0, dtype=float)
        q[list(FOLD_JOINTS)] = 0.0
        z0 = float(dyn.foot_position(q)[2])
        q[list(FOLD_JOINTS)] = _MEASURE_FOLD_RAD * FOLD_DIRECTION
        rise = float(dyn.foot_position(q)[2]) - z0
        #: hip-to-sole length of the free leg seen by the fold [m] (rise = L (1 - cos phi))
        self.leg_m = rise / (1.0 - math.cos(_MEASURE_FOLD_RAD))
        self._data = dyn.model.createData()

    def fold_rad(self, height_m: float, since_liftoff_s: float, until_touchdown_s: float) -> float:
        """The fold phi [rad] for the foot's planned height ``height_m`` [m] (module
        docstring), ``since_liftoff_s`` after the lift-off and ``until_touchdown_s`` before
        the planned touchdown."""
        fade = smoothstep(since_liftoff_s / CLEARANCE_BLEND_S)
        fade *= smoothstep(until_touchdown_s / CLEARANCE_BLEND_S)
        rise = fade * fade * floor_lift_m(height_m, CLEARANCE_M)
        if rise <= 0.0 or self.leg_m <= 0.0:
            return 0.0
        return math.acos(max(1.0 - rise / self.leg_m, -1.0))

    def unfolded_height_m(self, q: np.ndarray, q_plan: np.ndarray) -> float:
        """The foot's height [m] at the measured roll posture ``q`` with the fold joints at
        the plan's ``q_plan`` (the height the rolls alone give, the fold not counted)."""
        x = np.array(q, dtype=float)
        x[list(FOLD_JOINTS)] = np.asarray(q_plan)[list(FOLD_JOINTS)]
        pin.forwardKinematics(self.dyn.model, self._data, x)
        frame = pin.updateFramePlacement(self.dyn.model, self._data, self.dyn.foot_frame)
        return float(frame.translation[2])

    def offset(self, fold_rad: float) -> np.ndarray:
        """The fold on the model's joints [rad] (nq,)."""
        dq = np.zeros(self.dyn.model.nq)
        dq[list(FOLD_JOINTS)] = fold_rad * FOLD_DIRECTION
        return dq

    def gravity_nm(self, q: np.ndarray) -> np.ndarray:
        """The static gravity torque [N m] (nv,) at ``q`` (the fold's feedforward is its
        difference to the plan's posture)."""
        return np.array(pin.computeGeneralizedGravity(self.dyn.model, self._data, q))
