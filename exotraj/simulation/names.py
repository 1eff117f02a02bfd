"""The names the simulation offers before anything runs: the scenarios of both planes, the
reference kinds and the stance-ankle modes.

They live here, importing nothing, so that the command line builds its parser (``--help``,
``--scenario``, ``--references``, ``--ankle``) without importing the simulator, Pinocchio or
CasADi; ``sagittal.scenarios``, ``sagittal.references`` and ``frontal.scenarios`` re-export them.
"""

from __future__ import annotations

__all__ = [
    "ANKLE_MODES",
    "DEFAULT_ANKLE",
    "FRONTAL_SCENARIOS",
    "REFERENCE_KINDS",
    "SAGITTAL_SCENARIOS",
]

#: The sagittal scenarios and what each does (``sagittal.scenarios``).
SAGITTAL_SCENARIOS = {
    "nominal": "the exercise as programmed (Fig. 20-21)",
    "chair_posture": "seated keyframe programmed for a chair that is not there (Fig. 20-23)",
    "wrong_references": "a keyframe leaning grossly forward (Fig. 24-25)",
    "ankle_push": "the patient pushes the ankle forward, 35 N m (Fig. 26-29)",
    "push": "a bell-shaped external torque on a joint",
}
#: The joint references the sagittal primary loop follows (``sagittal.references``).
REFERENCE_KINDS = ("keyframe", "planned")
#: The frontal scenarios (``frontal.scenarios``).
FRONTAL_SCENARIOS = ("nominal", "foot_move_push", "lift_push", "erroneous_patient")
#: The stance ankle roll of the frontal exercises in single stance.
ANKLE_MODES = ("actuated", "passive")
#: The stance ankle of ``simulate_frontal`` / ``simulate_plan`` and of ``exotraj simulate|check
#: --ankle`` when none is named: the patent's passive ankle ([0074]; ``frontal.scenarios``).
DEFAULT_ANKLE = "passive"
