"""A user's ``Controller`` as the frontal loop's law: the same seam as the sagittal plane.

The frontal loop (``exotraj.simulation.frontal.simulator.run_frontal``) asks its law for more
than a torque: when the free foot is meant to leave the floor (``unloading``), when it is
being set down (``setting_down``), the references it tracks. ``ExternalFrontalLaw`` answers
those questions from the plan alone, exactly as the plan schedules its stances, and hands the
torque itself to the user's ``Controller``:

- ``step(Measurement, Reference)`` once per 1 ms control period, with the joint encoders
  (angle, velocity of every joint, in the model's joint order: stance ankle roll, stance hip
  roll, free hip roll, ...), the contact state ``Measurement.double_stance`` (the footplates'
  force switches), the inhibitor's level (1 while it engages) and, as ``Reference``, the
  plan's joint angles, velocities and motor torques at that time and the plan's contact (the
  planned torque is the feedforward: in double stance it includes the loading of the free
  foot that the plan's contact force asks for, and during a planned unloading the force
  ramping to zero);
- the foot's admittance, the ankle's compliance and the bumpless hand-over at a stance switch
  are the user's law's business: nothing is added to what ``step`` returns.

The contact opens when the free foot's vertical reaction reaches zero while the plan is
unloading it or in single stance (after ``MIN_DWELL_S`` at least in double stance, the dwell
of the switching argument), and closes when the plan sets the foot down: the same events as
exotraj's own frontal law.
"""

from __future__ import annotations

import math

import numpy as np

from exotraj.control.frontal.controller import MIN_DWELL_S
from exotraj.control.frontal.reference import FrontalReference
from exotraj.control.interface import Controller, Measurement, Reference
from exotraj.errors import ExotrajError

__all__ = ["ExternalFrontalLaw"]


class ExternalFrontalLaw:
    """The frontal loop's law around a user's ``controller`` (module docstring)."""

    #: A user's law drives every joint, the stance ankle included (no passive ankle here).
    passive_ankle = False

    def __init__(self, controller: Controller, reference: FrontalReference) -> None:
        self.controller = controller
        self.ref = reference
        nv = reference.sample("q", 0.0).shape[0]
        self.foot_offset_m = np.zeros(2)  # no admittance: the foot follows the plan
        self.ankle_offset_rad = 0.0
        #: Set by the loop while the inhibitor engages (its ankle gains; here: its level 1).
        self.ankle_override: tuple[float, float] | None = None
        self._double: bool | None = None
        self._switch_t = -math.inf
        self._nv = nv
        controller.reset()

    def update_admittance(self, force_n: np.ndarray, dt: float, frozen: bool,
                          stiffness_factor: float = 1.0, ankle_torque_nm: float = 0.0) -> None:
        """Nothing: a user's law has no admittance state in the loop (module docstring)."""

    def references(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The plan's joint angles [rad] and velocities [rad/s] at ``t`` [s]."""
        return self.ref.sample("q", t), self.ref.sample("v", t)

    def unloading(self, t: float) -> bool:
        """Whether the free foot is meant to leave the floor at ``t`` (module docstring)."""
        return not self.ref.is_double(t) and t - self._switch_t >= MIN_DWELL_S

    def setting_down(self, t: float) -> bool:
        """Whether the plan sets the free foot down at ``t``."""
        return self.ref.set_down_due(t)

    def foot_lift_m(self, t: float) -> float:
        """No correction of the foot's height reference [m]: the plan's own."""
        return 0.0

    def command(self, t: float, q: np.ndarray, v: np.ndarray, double: bool) -> np.ndarray:
        """The user's motor torque command [N m] for the measured state and contact."""
        if self._double is not None and double != self._double:
            self._switch_t = t
        self._double = double
        q_ref, v_ref = self.references(t)
        measurement = Measurement(
            time_s=t, angle_rad=q, velocity_rad_s=v, emg_nm=np.zeros(self._nv),
            inhibition=0.0 if self.ankle_override is None else 1.0, double_stance=double)
        reference = Reference(time_s=t, angle_rad=q_ref, velocity_rad_s=v_ref,
                              feedforward_nm=self.ref.sample("tau", t),
                              double_stance=self.ref.is_double(t))
        u = np.asarray(self.controller.step(measurement, reference), dtype=float)
        if u.shape != (self._nv,) or not np.all(np.isfinite(u)):
            raise ExotrajError(
                f"{type(self.controller).__name__}.step at {t:.3f} s returned {u!r}: "
                f"expected {self._nv} finite motor torques [N m] "
                f"{list(self.ref.plan.joint_names)}")
        return u
