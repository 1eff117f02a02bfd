"""Frontal scenarios of ``exotraj simulate`` for ``weight_shift`` and ``step_machine``.

- ``nominal``: the shipped protocol as planned, no disturbance.
- ``foot_move_push`` (Fig. 14-16): the plan lifts the free foot 4 cm (z); the patient moves it
  4 cm outward (y) through the foot admittance from 4 s; a bell-shaped 10 N m torque on the
  standing ankle at ``BELL_FOOT_MOVE_S`` (7 s: the shipped weight_shift lowers the foot at 8 s).
- ``lift_push`` (Fig. 18): step_machine, single stance from 2 s, lift 0.1 m from 3 s, bell at 6 s.
- ``erroneous_patient``: the patient's EMG asks for a large stance-ankle roll (tilting the body
  outward): through the compliance it moves the ankle reference; without the inhibitor the
  capture point leaves the foot; with it the compliance is frozen and the equilibrium kept.

Single stance here uses the stance ankle's motor (the protocol gives the ankle roll a
compliance: the device has it); the hips-only, passive-ankle design of [0074] is
``design_single_stance(..., actuated=[1, 2, 3, 4])`` (controllable: see the tests).
"""

from __future__ import annotations

import math

import numpy as np

from exotraj.control.frontal_control import (
    FootAdmittance,
    FrontalController,
    FrontalReference,
    schedule_single_stance,
)
from exotraj.control.frontal_inhibitor import FrontalInhibitor
from exotraj.errors import ExotrajError
from exotraj.model import Exoskeleton, Patient
from exotraj.protocol import load_exercise
from exotraj.reference.plan import Plan, plan_protocol
from exotraj.simulation.frontal_dynamics import FrontalDynamics, build_frontal_dynamics
from exotraj.simulation.frontal_simulator import FrontalInputs, FrontalResult, run_frontal

__all__ = ["BELL_PEAK_NM", "SCENARIOS", "bell", "simulate_frontal", "simulate_plan"]

SCENARIOS = ("nominal", "foot_move_push", "lift_push", "erroneous_patient")
#: Peak of the bell-shaped ankle disturbance [N m] ([0084]) and its width (std) [s].
BELL_PEAK_NM = 10.0
BELL_WIDTH_S = 0.15
BELL_FOOT_MOVE_S = 7.0
BELL_LIFT_S = 6.0
#: The foot_move_push outward move [m] ([0083]: about 4 cm).
FOOT_MOVE_Y_M = 0.04
#: The erroneous patient's ankle-roll torque intention [N m] (through the 300 N m/rad ankle
#: compliance: 0.13 rad, the body tilted ~12 cm at the hip: far past the 5 cm half foot).
ERRONEOUS_ANKLE_NM = 40.0


def bell(t: float, centre_s: float, peak: float, width_s: float = BELL_WIDTH_S) -> float:
    """A Gaussian bell of height ``peak`` centred at ``centre_s``."""
    return peak * math.exp(-0.5 * ((t - centre_s) / width_s) ** 2)


def _smooth(t: float, start_s: float, duration_s: float) -> float:
    s = min(max((t - start_s) / duration_s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def _admittance(plan: Plan, dyn: FrontalDynamics) -> FootAdmittance:
    k = float(plan.protocol.stiffness_nm_rad[2])
    b = float(plan.protocol.viscosity_nms_rad[2])
    leg = float(dyn.model.jointPlacements[2].translation[2])
    return FootAdmittance(k / leg**2, b / leg**2)


def simulate_plan(
    plan: Plan,
    scenario: str,
    *,
    inhibitor: bool = True,
    binding: str = "free",
    exo: Exoskeleton | None = None,
    duration_s: float | None = None,
) -> FrontalResult:
    """Run ``scenario`` on an already computed frontal ``plan``."""
    if scenario not in SCENARIOS:
        raise ExotrajError(f"scenario = {scenario!r}: expected one of {', '.join(SCENARIOS)}")
    exo = exo or Exoskeleton()
    dyn = build_frontal_dynamics(plan.patient, exo, plan.protocol.stance or "right", binding)
    ref = FrontalReference(plan)
    adm = _admittance(plan, dyn)
    ctrl = FrontalController(
        dyn,
        ref,
        schedule_single_stance(dyn, ref, np.arange(5)),
        adm,
        ankle_compliance=(
            float(plan.protocol.stiffness_nm_rad[0]),
            float(plan.protocol.viscosity_nms_rad[0]),
        ),
    )
    inputs = FrontalInputs()
    ankle_k = float(plan.protocol.stiffness_nm_rad[0])
    if scenario == "foot_move_push":
        force = adm.stiffness_n_m * FOOT_MOVE_Y_M
        inputs = FrontalInputs(
            ankle_disturbance_nm=lambda t: bell(t, BELL_FOOT_MOVE_S, BELL_PEAK_NM),
            patient_foot_force_n=lambda t: np.array(
                [force * (_smooth(t, 4.0, 1.0) - _smooth(t, 7.6, 0.4)), 0.0]
            ),
        )
    elif scenario == "lift_push":
        inputs = FrontalInputs(ankle_disturbance_nm=lambda t: bell(t, BELL_LIFT_S, BELL_PEAK_NM))
    elif scenario == "erroneous_patient":
        inputs = FrontalInputs(
            patient_ankle_nm=lambda t: (
                ERRONEOUS_ANKLE_NM * (_smooth(t, 5.0, 0.5) - _smooth(t, 6.5, 0.5))
            )
        )
    inhib = (
        FrontalInhibitor(
            dyn.stance_ankle_y_m,
            exo.footplate.frontal_half_width_m,
            ankle_k,
            float(plan.protocol.viscosity_nms_rad[0]),
        )
        if inhibitor
        else None
    )
    return run_frontal(
        dyn,
        ctrl,
        inputs,
        inhibitor=inhib,
        exercise=plan.protocol.name,
        scenario=scenario,
        duration_s=duration_s,
        half_width_m=exo.footplate.frontal_half_width_m,
    )


def simulate_frontal(
    exercise_name: str,
    scenario: str,
    patient: Patient | None = None,
    *,
    inhibitor: bool = True,
    seed: int = 0,
    binding: str = "free",
    exo: Exoskeleton | None = None,
) -> FrontalResult:
    """Plan ``exercise_name`` for ``patient`` and run ``scenario`` (deterministic: ``seed`` is
    accepted for the CLI's signature; no random input is used)."""
    protocol = load_exercise(exercise_name)
    if protocol.plane != "frontal":
        raise ExotrajError(f"exercise {exercise_name!r} is {protocol.plane}: expected frontal")
    plan = plan_protocol(protocol, patient or Patient(), exo)
    return simulate_plan(plan, scenario, inhibitor=inhibitor, binding=binding, exo=exo)
