"""The device's capability at plan time: the torque reserve a plan keeps, and the refusal.

A plan is followed in closed loop: the postural loop's corrections, the primary loop's
feedback on the patient's EMG torque and the sensors' noise add torque to the planned one.
The plan therefore uses at most ``PLANNED_TORQUE_FRACTION`` of each motor's limit (the joint
NLP bounds its torques there, ``JointPlanSettings.torque_fraction``; the static pre-checks
hold the keyframes' gravity torques to it), and keeps the rest, the reserve, for the loop.

Why 0.85 (a 15 % reserve): the largest |simulated motor torque - planned torque| of the
nominal closed loop (``exotraj check``: postural loop, inhibitor, EMG noise seed 0) over the
shipped exercises, default patient (1.75 m, 75 kg), is 2.0 % of the motor in the sagittal
exercises (ankle_pitch, 5.9 N m of 300 N m) and 14.3 % in the frontal ones (right_hip_roll,
28.7 N m of 200 N m, where weight_shift and step_machine load the left foot again: the
closed loop splits the double-stance load otherwise than the plan). 15 % covers both; the
measurement is tests/reference/test_capability_grid.py's (acceptance).

When the motors cannot carry the patient through the exercise with that reserve, the plan
raises an `InfeasiblePlan` (``exotraj.reference.precheck`` for the static postures,
``exotraj.reference.plan_failures`` for the motion) that names the phase, the time, the
joint, the torque required and the torque available (`torque_shortfall`: in N m and in N m
per kg of the patient's body mass, the clinical normalisation of joint moments), and what to
change (`torque_suggestion`).
"""

from __future__ import annotations

import numpy as np

from exotraj.errors import PatientError

__all__ = ["PLANNED_TORQUE_FRACTION", "TORQUE_SAMPLING_SLACK", "check_torque_fraction",
           "torque_shortfall", "torque_suggestion"]

#: The fraction of each motor's torque limit a plan may use [-] (module docstring).
PLANNED_TORQUE_FRACTION = 0.85
#: The NLP bounds the torques at its nodes (every 20 ms sagittal, 40 ms frontal); the plan,
#: sampled at the protocol's rate between them, may exceed the bound by this fraction of the
#: motor's limit [-] (the reserve stays above 14 %; sit_to_stand's knee held to 41 % by the
#: NLP peaks at 41.01 % between the nodes).
TORQUE_SAMPLING_SLACK = 0.01

#: What to change, in the therapist's words, per joint kind (a plan needs the torque either
#: to accelerate, where slower helps, or to hold a posture, where shallower helps).
_SUGGESTIONS = {
    "ankle_pitch": "bring the COG back over the ankle (less ankle_pitch or trunk lean)",
    "ankle_roll": "shift less weight sideways (a smaller ankle roll)",
    "knee_pitch": "bend the knee less (knee_pitch closer to 0)",
    "hip_pitch": "lean the trunk less (hip_pitch closer to the thigh's tilt)",
    "hip_roll": "a smaller lift or weight shift, or keep both feet on the ground "
                "(single stance carries the body on one hip roll motor)",
}


def check_torque_fraction(fraction: float, name: str = "torque_fraction") -> float:
    """``fraction`` if it is in (0, 1], else PatientError."""
    if not (np.isfinite(fraction) and 0.0 < fraction <= 1.0):
        raise PatientError(name, fraction, "a fraction of the motor limit in (0, 1]")
    return float(fraction)


def torque_suggestion(joint: str, static: bool) -> str:
    """What to change when ``joint`` lacks torque: for a posture held against gravity
    (``static``) a shallower posture, for a motion also slower or another strategy."""
    kind = joint.removeprefix("right_").removeprefix("left_")
    motion = _SUGGESTIONS.get(kind, f"move {joint} less")
    if static:
        return f"{motion}, or another exercise for this patient"
    return (f"make the phase slower (a longer duration_s), {motion}, or another strategy "
            "(the protocol's strategy key)")


def torque_shortfall(joint: str, required_nm: float, limit_nm: float, mass_kg: float,
                     fraction: float = PLANNED_TORQUE_FRACTION) -> str:
    """``joint`` needs ``required_nm`` [N m] where its motor (limit ``limit_nm`` [N m]) gives
    the plan ``fraction`` of it, in words, in N m and in N m per kg of the patient's body
    mass ``mass_kg`` [kg]."""
    available = fraction * limit_nm
    return (f"{required_nm:.0f} N m ({required_nm / mass_kg:.2f} N m/kg) at {joint}, above "
            f"the {available:.0f} N m ({available / mass_kg:.2f} N m/kg) its motors give the "
            f"plan ({100 * fraction:.0f} % of {limit_nm:.0f} N m, the rest a reserve for "
            "feedback, EMG and noise)")
