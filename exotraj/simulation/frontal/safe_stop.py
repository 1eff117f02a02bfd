"""The supervisor's per-cycle watch and safe stop in the frontal loop
(``exotraj.control.supervisor``, the sagittal loop's rules; ``FrontalWatch``).

The watch reads what the device measures: the angles the law reads (with a sensor fault, the
noisy ones: ``FaultyFrontalLaw.measured_q``), the law's command, and the capture point, the
centre of pressure and the COG against the support of the contact mode (the stance foot in
single stance, the two feet's hull in double: ``exotraj.simulation.frontal.simulator``). Its
rules are the supervisor's: joint ranges, sustained torque saturation, the encoders' noise,
the capture point within ``capture_margin_m`` of a support edge, the footplates' centre of
pressure against the COG (the EMG channel rules are not read: the frontal intentions are
forces and torques the admittance filters, not raw channels), and one of the frontal plane:

- ``emg_lean``: the lean the patient's stance-ankle intention asks through the ankle's
  compliance (``FrontalController.ankle_offset_rad``, C_o / k: the EMG read against the model)
  beyond ``lean_limit_rad``, the lean that takes the COG at the plan's height within
  ``capture_margin_m`` of the foot's edge (``scenarios``: (half width - capture_margin_m) /
  z_c, 0.026 rad for the default patient). No posture so leant balances on the stance foot:
  the intention contradicts the motion the plan can carry, and it shows before the body
  moves, earlier than the capture point reaches its margin (the times: CHANGELOG; the
  nominal runs' largest lean: ``tests/simulation/frontal/test_faults_acceptance.py``). With
  the inhibitor on, the compliance is frozen first and the rule does not fire.

The safe stop: from the cycle after the violation the law tracks a stop reference
(``StopReference``): the joint references brake from the reference state at the violation,
critically damped (``exotraj.simulation.sagittal.safe_stop.stop_profile``, T =
``stop_time_constant_s``), everything else the law reads of its plan (torques, contact mode,
foot, unloading) held at the violation: the contact mode stays what it was (a planned lift-off
or touchdown does not come), and the patient's intentions are no longer followed (the loop
zeroes them). The stance ankle's motor holds the ankle (the inhibitor's stiffened
compliance, ``ankle_gains``, set as the law's ``ankle_override`` by the loop; on a passive ankle the
loop runs the inhibited single-stance designs and clips the ankle torque so that the centre
of pressure stays 1 cm inside the foot): a body off its balance on a passive ankle cannot be
held by the hips alone within the hips' torque limits. Then held to the plan's end; a single
stance stays one (the free foot held where it is).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.control.frontal.inhibitor import STIFFNESS_FACTOR
from exotraj.control.supervisor import Supervisor, SupervisorSettings
from exotraj.model.frontal.dynamics import STEP_S
from exotraj.simulation.sagittal.safe_stop import StopRecord, stop_profile

__all__ = ["FrontalWatch", "StopReference"]

#: The stop reference's joint profiles; the other names are held at the violation.
_MOVING = ("q", "v", "a")


class StopReference:
    """``reference`` (a ``FrontalReference``) with the safe stop from ``t_s`` [s] (module
    docstring); ``time_constant_s`` [s]."""

    def __init__(self, reference, t_s: float, time_constant_s: float) -> None:  # type: ignore[no-untyped-def]
        self.inner, self.t_s, self.time_constant_s = reference, t_s, time_constant_s
        self.q_s = np.array(reference.sample("q", t_s), dtype=float)
        self.v_s = np.array(reference.sample("v", t_s), dtype=float)

    def __getattr__(self, name: str):  # type: ignore[no-untyped-def]
        return getattr(self.__dict__["inner"], name)

    def sample(self, name: str, t: float) -> np.ndarray:
        if t <= self.t_s:
            return self.inner.sample(name, t)
        if name not in _MOVING:
            return self.inner.sample(name, self.t_s)
        profile = stop_profile(self.q_s, self.v_s, np.array([[t - self.t_s]]),
                               self.time_constant_s)
        return profile[_MOVING.index(name)][0]

    def _held(self, t: float) -> float:
        return min(t, self.t_s)

    def is_double(self, t: float) -> bool:
        return bool(self.inner.is_double(self._held(t)))

    def unload_force_n(self, t: float) -> float:
        return float(self.inner.unload_force_n(self._held(t)))

    def in_unload_ramp(self, t: float) -> bool:
        return bool(self.inner.in_unload_ramp(self._held(t)))

    def set_down_due(self, t: float) -> bool:
        return bool(self.inner.set_down_due(self._held(t)))

    def until_touchdown_s(self, t: float) -> float:
        return float(self.inner.until_touchdown_s(self._held(t)))

    def since_touchdown_s(self, t: float) -> float:
        return float(self.inner.since_touchdown_s(self._held(t)))


@dataclass(slots=True)
class FrontalWatch:
    """The supervisor of one frontal run (module docstring): ``supervisor`` built on the
    robot's ranges and limits; ``record``: what it did (``StopRecord``)."""

    supervisor: Supervisor
    settings: SupervisorSettings
    record: StopRecord
    ankle_gains: tuple[float, float] | None = None
    lean_limit_rad: float = float("inf")

    @classmethod
    def build(cls, lower_rad: np.ndarray, upper_rad: np.ndarray, limit_nm: np.ndarray,
              settings: SupervisorSettings | None = None,
              ankle_gains: tuple[float, float] | None = None,
              lean_limit_rad: float = float("inf")) -> FrontalWatch:
        s = settings or SupervisorSettings()
        return cls(Supervisor(s, lower_rad, upper_rad, limit_nm, (-1.0, 1.0), STEP_S), s,
                   StopRecord(), ankle_gains, lean_limit_rad)

    @classmethod
    def for_plan(cls, plan, robot, limit_nm: np.ndarray, half_width_m: float,  # type: ignore[no-untyped-def]
                 settings: SupervisorSettings | None = None) -> FrontalWatch:
        """The watch of a run of ``plan`` (a ``Plan``) on ``robot`` (its joint ranges), the
        motors saturating at ``limit_nm`` [N m], the feet ``half_width_m`` wide on each side
        of the ankle [m]: ``ankle_gains`` the protocol's stance-ankle compliance stiffened as
        the inhibitor's ([0117]), ``lean_limit_rad`` (module docstring) at the plan's highest
        COG."""
        s = settings or SupervisorSettings()
        stiffness = float(plan.protocol.stiffness_nm_rad[0])
        viscosity = float(plan.protocol.viscosity_nms_rad[0])
        height_m = float(np.max(np.asarray(plan.com_m)[:, 2]))
        return cls.build(np.asarray(robot.lower_rad), np.asarray(robot.upper_rad), limit_nm, s,
                         ankle_gains=(STIFFNESS_FACTOR * stiffness, STIFFNESS_FACTOR * viscosity),
                         lean_limit_rad=(half_width_m - s.capture_margin_m) / height_m)

    def _lean(self, controller) -> str | None:  # type: ignore[no-untyped-def]
        lean = float(getattr(controller, "ankle_offset_rad", 0.0))
        if abs(lean) > self.lean_limit_rad:
            return (f"emg_lean: the patient's ankle intention asks a lean of {lean:+.3f} rad, "
                    f"past the {self.lean_limit_rad:.3f} rad the stance foot can carry")
        return None

    @property
    def stopped(self) -> bool:
        return self.record.stopped_at_s is not None

    def cycle(self, controller, t: float, q: np.ndarray, v: np.ndarray, u: np.ndarray,  # type: ignore[no-untyped-def]
              support: tuple[float, float], watched: tuple[float, float, float]) -> None:
        """One cycle after the command ``u`` [N m] at ``t`` [s]: the watch, the stop on its
        first violation (``controller.ref`` becomes a ``StopReference``), the settling."""
        record = self.record
        if self.stopped:
            if record.settled_at_s is None and float(np.max(np.abs(v))) < \
                    self.settings.stop_speed_rad_s:
                record.settled_at_s = t
            return
        measured = getattr(controller, "measured_q", None)
        angle = (q if measured is None else measured).tolist()
        com_y, capture_y, cop_y = watched
        self.supervisor.set_support(support)
        reason = self.supervisor.watch(angle, np.asarray(u, dtype=float).tolist(), [],
                                       (capture_y, 0.0, 1.0),
                                       cop_y, com_y, True) or self._lean(controller)
        if reason is not None:
            record.stopped_at_s, record.reason = t, reason
            controller.ref = StopReference(controller.ref, t,
                                           self.settings.stop_time_constant_s)
