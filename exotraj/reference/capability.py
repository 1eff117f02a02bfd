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

The frontal closed loop adds torque in proportion to the body it carries: where the load
passes between the feet (the loop's double-stance split differs from the plan's, and the
stance hip roll takes the free leg's share at lift-off) it added 28.7 N m for 75 kg
(0.38 N m/kg) and 45.5 N m at the lift-off of weight_shift for 2.0 m / 128 kg (0.36 N m/kg,
23 % of the hip roll motor). That addition comes on top of the torque that holds the body on
one foot, so a frontal plan's static postures (the pre-check: ``validate`` and ``plan``) keep,
besides the 15 %, a reserve per kg of the patient on its largest motor, the stance hip roll
(`planned_torque_fraction`; ``PlanSettings.frontal_reserve_nm_per_kg``, by default
``FRONTAL_RESERVE_NM_PER_KG``): 85 % of each motor up to 75 kg, 78 % for 112 kg, 74 % for
128 kg. 2.0 m / 128 kg weight_shift and step_machine are refused (150 N m needed to stand on
the right hip roll, 149 N m available), 1.94 m / 112 kg and 1.95 m / 110 kg plan. The motion
(the joint NLP) keeps the 85 %: with the per-kg share there too the NLP refused the
1.95 m / 110 kg step_machine (the passive stance ankle cannot be balanced in the hold at
78 %).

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

__all__ = ["FRONTAL_RESERVE_NM_PER_KG", "PLANNED_TORQUE_FRACTION", "TORQUE_SAMPLING_SLACK",
           "check_torque_fraction", "planned_torque_fraction", "torque_shortfall",
           "torque_suggestion"]

#: The fraction of each motor's torque limit a plan may use [-] (module docstring).
PLANNED_TORQUE_FRACTION = 0.85
#: The frontal closed loop's added torque per kg of the patient's body mass [N m/kg]
#: (module docstring: 0.38 and 0.36 N m/kg measured), ``frontal_reserve_nm_per_kg``'s default.
FRONTAL_RESERVE_NM_PER_KG = 0.4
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


def planned_torque_fraction(plane: str, mass_kg: float, max_torque_nm: np.ndarray,
                            fraction: float = PLANNED_TORQUE_FRACTION,
                            frontal_reserve_nm_per_kg: float = 0.0) -> float:
    """The share of each motor a plan of ``plane`` may use for a patient of ``mass_kg`` [kg]:
    ``fraction``, and in the frontal plane at most 1 - ``frontal_reserve_nm_per_kg``
    [N m/kg] x mass / the largest of ``max_torque_nm`` [N m] (module docstring) [-]."""
    if plane != "frontal" or frontal_reserve_nm_per_kg == 0.0:
        return fraction
    largest = float(np.max(max_torque_nm))
    return check_torque_fraction(min(fraction, 1.0 - frontal_reserve_nm_per_kg * mass_kg
                                     / largest), "frontal torque share")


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
