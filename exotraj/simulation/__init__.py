"""Closed-loop simulation: Pinocchio forward dynamics + patient (EMG) model + disturbances,
with the run-time loops of ``exotraj.control``; the scenarios of the patent's Fig. 20-29."""

from __future__ import annotations

from typing import TYPE_CHECKING

from exotraj._lazy import lazy_exports

if TYPE_CHECKING:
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

#: Each public name -> the module that defines it, imported on first use (PEP 562), so
#: that importing one light submodule does not import the whole stage.
_HOMES = {
    "INTENTIONS": "exotraj.simulation.sagittal.patient_model",
    "BellTorque": "exotraj.simulation.sagittal.patient_model",
    "MuscleSettings": "exotraj.simulation.sagittal.patient_model",
    "PatientModel": "exotraj.simulation.sagittal.patient_model",
    "bell_profile": "exotraj.simulation.sagittal.patient_model",
    "MultibodyPlant": "exotraj.simulation.sagittal.plant",
    "REFERENCE_KINDS": "exotraj.simulation.sagittal.references",
    "SimulationReference": "exotraj.simulation.sagittal.references",
    "keyframe_reference": "exotraj.simulation.sagittal.references",
    "planned_reference": "exotraj.simulation.sagittal.references",
    "SimulationResult": "exotraj.simulation.sagittal.result",
    "CHAIR_POSTURE_RAD": "exotraj.simulation.sagittal.scenarios",
    "SCENARIOS": "exotraj.simulation.sagittal.scenarios",
    "ScenarioError": "exotraj.simulation.sagittal.scenarios",
    "ScenarioOptions": "exotraj.simulation.sagittal.scenarios",
    "build_problem": "exotraj.simulation.sagittal.scenarios",
    "prepare_protocol": "exotraj.simulation.sagittal.scenarios",
    "simulate_exercise": "exotraj.simulation.sagittal.scenarios",
    "SimulationProblem": "exotraj.simulation.sagittal.simulator",
    "SimulationSettings": "exotraj.simulation.sagittal.simulator",
    "build_controllers": "exotraj.simulation.sagittal.simulator",
    "simulate": "exotraj.simulation.sagittal.simulator",
}

__getattr__, __dir__ = lazy_exports(__name__, _HOMES)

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
