"""Closed-loop simulation: Pinocchio forward dynamics + patient (EMG) model + disturbances,
with the run-time loops of ``exotraj.control``; the scenarios of the patent's Fig. 20-29."""

from exotraj.simulation.sagittal.patient_model import (
    INTENTIONS,
    BellTorque,
    MuscleSettings,
    PatientModel,
    bell_profile,
)
from exotraj.simulation.sagittal.plant import MultibodyPlant
from exotraj.simulation.sagittal.references import (
    REFERENCE_KINDS,
    SimulationReference,
    keyframe_reference,
    planned_reference,
)
from exotraj.simulation.sagittal.result import SimulationResult
from exotraj.simulation.sagittal.scenarios import (
    CHAIR_POSTURE_RAD,
    SCENARIOS,
    ScenarioError,
    ScenarioOptions,
    build_problem,
    prepare_protocol,
    simulate_exercise,
)
from exotraj.simulation.sagittal.simulator import (
    SimulationProblem,
    SimulationSettings,
    build_controllers,
    simulate,
)

__all__ = [
    "CHAIR_POSTURE_RAD",
    "INTENTIONS",
    "REFERENCE_KINDS",
    "SCENARIOS",
    "BellTorque",
    "MultibodyPlant",
    "MuscleSettings",
    "PatientModel",
    "ScenarioError",
    "ScenarioOptions",
    "SimulationProblem",
    "SimulationReference",
    "SimulationResult",
    "SimulationSettings",
    "bell_profile",
    "build_controllers",
    "build_problem",
    "keyframe_reference",
    "planned_reference",
    "prepare_protocol",
    "simulate",
    "simulate_exercise",
]
