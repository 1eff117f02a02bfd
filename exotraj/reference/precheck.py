"""The plan's static pre-checks: what makes a protocol unplannable, found before any solver.

Run by `exotraj.reference.plan.plan_protocol` before the COG QP and the joint NLP, and by
``exotraj validate`` (`exotraj.reference.validation`), so that a file that validates plans as
far as statics and motor speeds go. Every keyframe (the start of ``phases[0]``, then the end
of each phase) is checked on the patient's model:

- each joint inside its range, limits included (`within_joint_range`, the rule the protocol
  files follow; it only catches protocols built in code, a file never gets this far);
- its static COG (= the ZMP at rest) inside the phase's support region shrunk by the planning
  margin: the COG passes through it, at rest at the rest keyframes (``rests``: there the ZMP
  is the static COG), and the COG QP keeps the ZMP ``cog_margin_m`` inside the region along
  its axis, the joint NLP ``zmp_margin_m`` inside the stance foot along the other;
- its gravity torques within the share of the motors a plan may use
  (``exotraj.reference.capability``: the rest is the closed loop's reserve), where statics
  decide them: sagittal, and the frontal keyframes that end a single-stance phase (one foot
  on the ground; in double stance the split between the feet is the plan's);

and each phase long enough for the keyframe path (``rests.keyframe_path``: minimum jerk between
rest points) at the motors' speeds; and, if the last phase states no posture, its ZMP target
(where the plan ends at rest) inside the planning margin. A `PrecheckProblem` says which
phase, when, what, the bound and what to change; `exotraj.reference.plan_failures` uses the
same form for the solvers' failures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from exotraj.errors import InfeasiblePlan
from exotraj.model import Robot
from exotraj.model.exoskeleton import within_joint_range
from exotraj.protocol import Protocol
from exotraj.reference.capability import (
    PLANNED_TORQUE_FRACTION,
    torque_shortfall,
    torque_suggestion,
)
from exotraj.reference.layout import PlanLayout
from exotraj.reference.rests import keyframe_path
from exotraj.reference.seat import seated_gravity_torque

__all__ = ["PrecheckProblem", "precheck_error", "precheck_keyframes", "precheck_speeds",
           "seat_fit_problem"]

#: Samples of the keyframe path per phase for its peak speed (odd: a lone minimum-jerk
#: segment peaks at its middle sample).
_SPEED_SAMPLES = 101


@dataclass(frozen=True, slots=True)
class PrecheckProblem:
    """One pre-check problem of one protocol.

    source: the protocol's file (or name); phase_index / phase_label: the phase (``phases[i]``,
    counted from 0); time_s: the keyframe's time, or the phase's start for a speed [s];
    quantity: what is out of bounds (``static COG x``, ``knee_pitch gravity torque``,
    ``duration_s``, ...); value / bound: its value and the bound it crosses, in ``unit``;
    key: the key path of the value to change; allowed: what is allowed, in words; what: the
    problem in words; suggestion: what to change.
    """

    source: str
    phase_index: int
    phase_label: str
    time_s: float
    quantity: str
    value: float
    bound: float
    unit: str
    key: str
    allowed: str
    what: str
    suggestion: str

    @property
    def phase(self) -> str:
        """``phases[i] 'label'`` (no label: ``phases[i]``)."""
        label = f" '{self.phase_label}'" if self.phase_label else ""
        return f"phases[{self.phase_index}]{label}"

    @property
    def message(self) -> str:
        """One line: file, phase, time, the problem and what to change."""
        return (f"{self.source}: {self.phase} (t = {self.time_s:.2f} s): {self.what}; "
                f"{self.suggestion}")

    def as_dict(self) -> dict[str, Any]:
        """``{"key", "value", "allowed", "message"}`` and the structured fields."""
        return {"key": self.key, "value": self.value, "allowed": self.allowed,
                "message": self.message, "phase_index": self.phase_index,
                "phase_label": self.phase_label, "time_s": self.time_s,
                "quantity": self.quantity, "bound": self.bound, "unit": self.unit,
                "suggestion": self.suggestion}


def precheck_error(problems: tuple[PrecheckProblem, ...]) -> InfeasiblePlan:
    """The InfeasiblePlan of the pre-check ``problems`` (one line each)."""
    return InfeasiblePlan("\n".join(p.message for p in problems), problems=problems)


def _where(protocol: Protocol) -> str:
    return protocol.source or protocol.name


def _keyframe_phase(protocol: Protocol, i: int) -> tuple[int, str, str]:
    """Keyframe ``i`` as (phase index, phase label, key path of its posture)."""
    index = max(i - 1, 0)
    key = f"phases[{index}].{'start_posture_deg' if i == 0 else 'posture_deg'}"
    return index, protocol.phases[index].label, key


def precheck_keyframes(protocol: Protocol, robot: Robot, layout: PlanLayout, *,
                       cog_margin_m: float, zmp_margin_m: float, mass_kg: float,
                       torque_fraction: float = PLANNED_TORQUE_FRACTION
                       ) -> tuple[PrecheckProblem, ...]:
    """The keyframe problems of ``protocol`` on ``robot`` (module docstring); () if none.

    cog_margin_m: the COG QP's margin along the plan's axis [m]; zmp_margin_m: the joint NLP's
    margin of the stance foot's centre of pressure, along the other axis [m]; mass_kg: the
    patient's body mass [kg]; torque_fraction: the share of each motor's limit a plan may
    use [-].
    """
    problems: list[PrecheckProblem] = []
    data = robot.model.createData()
    margins = [zmp_margin_m, zmp_margin_m]
    margins[layout.axis] = cog_margin_m
    for i, (time_s, key) in enumerate(zip(protocol.keyframe_times_s, protocol.keyframes_rad,
                                          strict=True)):
        phase, label, path = _keyframe_phase(protocol, i)
        head = (_where(protocol), phase, label, float(time_s))
        outside = [j for j, name in enumerate(robot.joint_names)
                   if not within_joint_range(key[j], robot.lower_rad[j], robot.upper_rad[j])]
        for j in outside:
            name, lo, hi = robot.joint_names[j], robot.lower_rad[j], robot.upper_rad[j]
            allowed = f"{math.degrees(lo):g}..{math.degrees(hi):g} deg (limits included)"
            problems.append(PrecheckProblem(
                *head, f"{name} angle", math.degrees(key[j]),
                math.degrees(hi if key[j] > hi else lo), "deg", f"{path}.{name}", allowed,
                f"{name} = {math.degrees(key[j]):.2f} deg is outside its range {allowed}",
                f"keep {name} within its range"))
        if outside:
            continue  # the model is not evaluated outside its ranges
        com = robot.com(key, data)
        region = layout.regions[phase]
        if layout.seat is not None and layout.seat.touchdown[i]:  # the seat catches the COG
            region = layout.regions[i]
        for axis in (0, 1):
            low, high = region[2 * axis] + margins[axis], region[2 * axis + 1] - margins[axis]
            if not low <= com[axis] <= high:
                problems.append(_cog_problem(head, path, protocol, layout, axis, com[axis],
                                             (low, high), margins[axis]))
        if layout.free_foot is None or (i > 0 and not layout.double[i - 1]):
            tau = pin.computeGeneralizedGravity(robot.model, data, key)
            if layout.seat is not None and layout.seat.on_seat[i]:  # the legs rest
                tau = seated_gravity_torque(robot, key)[0]
            for name, t, limit in zip(robot.joint_names, tau, robot.max_torque_nm, strict=True):
                available = torque_fraction * limit
                if abs(t) > available:
                    problems.append(PrecheckProblem(
                        *head, f"{name} gravity torque", abs(float(t)), float(available),
                        "N m", path, f"|torque| <= {available:.0f} N m",
                        "holding the posture against gravity needs "
                        + torque_shortfall(name, abs(float(t)), float(limit), mass_kg,
                                           torque_fraction),
                        torque_suggestion(name, static=True)))
    return tuple(problems) + _end_target(protocol, layout, cog_margin_m)


def seat_fit_problem(protocol: Protocol, err: InfeasiblePlan) -> PrecheckProblem:
    """The pre-check problem of a seated posture that cannot reach the seat (``err``:
    `exotraj.reference.seat.fit_to_seat`'s)."""
    text = str(err).removeprefix(f"{_where(protocol)}: ")
    key, _, rest = text.partition(": ")
    what, _, suggestion = rest.rpartition("; ")
    index = int(key.split("]")[0].removeprefix("phases[")) if key.startswith("phases[") else 0
    time_s = float(protocol.keyframe_times_s[index + (0 if "start_posture" in key else 1)])
    return PrecheckProblem(_where(protocol), index, protocol.phases[index].label, time_s,
                           "seated posture", math.nan, math.nan, "deg", key,
                           "a seated posture whose thighs reach the seat", what, suggestion)


def _end_target(protocol: Protocol, layout: PlanLayout, margin_m: float
                ) -> tuple[PrecheckProblem, ...]:
    """If the last phase states no posture, the plan ends at rest over its ZMP target (the
    plan puts the target of a stated posture at its static COG, checked above)."""
    axis, index = layout.axis, len(protocol.phases) - 1
    low = layout.regions[index][2 * axis] + margin_m
    high = layout.regions[index][2 * axis + 1] - margin_m
    target = float(protocol.zmp_targets_m[-1])
    if protocol.phases[index].posture_rad or low <= target <= high:
        return ()
    head = (_where(protocol), index, protocol.phases[index].label,
            float(protocol.keyframe_times_s[-1]))
    return (_end_target_problem(head, axis, target, (low, high), margin_m),)


def _cog_problem(head: tuple[str, int, str, float], path: str, protocol: Protocol,
                 layout: PlanLayout, axis: int, com_m: float, bounds: tuple[float, float],
                 margin_m: float) -> PrecheckProblem:
    """The problem of a static COG ``com_m`` [m] outside ``bounds`` [m] along ``axis``."""
    low, high = bounds
    high_side = com_m > high
    bound = high if high_side else low
    allowed = f"{100 * low:+.1f}..{100 * high:+.1f} cm"
    if axis == 0:
        place = (f"{100 * abs(com_m):.1f} cm {'in front of' if com_m >= 0 else 'behind'} "
                 f"the ankle{'s' if layout.free_foot else ''}")
    else:
        place = (f"at y = {100 * com_m:+.1f} cm ({'left' if com_m >= 0 else 'right'} of the "
                 "midpoint between the ankles)")
    what = (f"the static COG is {place}, outside the {100 * margin_m:g} cm planning margin of "
            f"the support region (allowed {allowed} along {'xy'[axis]})")
    return PrecheckProblem(*head, f"static COG {'xy'[axis]}", com_m, bound, "m", path,
                           f"{'xy'[axis]} in {allowed}", what,
                           _cog_suggestion(protocol, axis, high_side))


def _end_target_problem(head: tuple[str, int, str, float], axis: int, target_m: float,
                        bounds: tuple[float, float], margin_m: float) -> PrecheckProblem:
    """The problem of a final ZMP target ``target_m`` [m] outside ``bounds`` [m]."""
    low, high = bounds
    name = "zmp_target_y_m" if axis else "zmp_target_m"
    allowed = f"{100 * low:+.1f}..{100 * high:+.1f} cm"
    return PrecheckProblem(
        *head, f"final ZMP target {'xy'[axis]}", target_m, high if target_m > high else low, "m",
        f"phases[{head[1]}].{name}", f"{'xy'[axis]} in {allowed}",
        f"the exercise ends at rest over the ZMP target {100 * target_m:+.1f} cm, outside the "
        f"{100 * margin_m:g} cm planning margin of the support region (allowed {allowed} "
        f"along {'xy'[axis]})", f"end with a posture_deg, or bring {name} inside {allowed}")


def _cog_suggestion(protocol: Protocol, axis: int, high_side: bool) -> str:
    """What moves the static COG back inside, from the joints' signs (problems/README.md)."""
    if protocol.plane == "sagittal":
        if high_side:
            return "lean the trunk back (less hip_pitch) or tilt the shanks back (less ankle_pitch)"
        return "lean the trunk forward or tilt the shanks forward (more hip_pitch or ankle_pitch)"
    free, ankle = protocol.free_side, protocol.joint_names[0]
    if axis == 0:
        if high_side:
            return f"swing the free thigh back (less {free}_hip_pitch)"
        return f"bend the free knee less ({free}_knee_pitch closer to 0)"
    if high_side:  # too far left: a positive ankle roll tilts the legs to the right (-y)
        return f"tilt the legs further to the right (more {ankle})"
    return f"tilt the legs less to the right (less {ankle})"


def precheck_speeds(protocol: Protocol, robot: Robot) -> tuple[PrecheckProblem, ...]:
    """The phases too short for the keyframe path at the motors' speeds: its peak speed in the
    phase (sampled at ``_SPEED_SAMPLES`` points; on a lone minimum-jerk segment 1.875 times
    the average) above a motor's, and the duration that scales it down to the limit."""
    problems: list[PrecheckProblem] = []
    times, keys = protocol.keyframe_times_s, protocol.keyframes_rad
    # Every phase's samples in one call: the path's cost grows with the number of phases.
    t = np.linspace(times[:-1], times[1:], _SPEED_SAMPLES, axis=1).ravel()
    peaks = np.abs(keyframe_path(protocol, t)[1]).reshape(len(keys) - 1, _SPEED_SAMPLES, -1)
    for i in range(1, len(keys)):
        span = float(times[i] - times[i - 1])
        move = np.abs(keys[i] - keys[i - 1])
        speeds = peaks[i - 1].max(axis=0)
        for name, moved, peak, limit in zip(robot.joint_names, move, speeds,
                                            robot.max_speed_rad_s, strict=True):
            if peak > limit:
                needed = math.ceil(100.0 * span * peak / limit) / 100.0
                problems.append(PrecheckProblem(
                    _where(protocol), i - 1, protocol.phases[i - 1].label, float(times[i - 1]),
                    "duration_s", span, needed, "s", f"phases[{i - 1}].duration_s",
                    f">= {needed:g} s",
                    f"{name} moves {math.degrees(moved):.0f} deg in {span:g} s, a peak of "
                    f"{peak:.2f} rad/s on the minimum-jerk path, above its motor's "
                    f"{limit:.2f} rad/s", f"make duration_s at least {needed:g} s or move "
                    f"{name} less"))
    return tuple(problems)
