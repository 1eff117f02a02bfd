"""The frontal H-infinity design attached to a frontal run (``exotraj design --plane frontal``).

``DesignedFrontal.attach`` builds the run's patient (the hips' EMG intention, with its noise)
and hands the designed controller of ``exotraj.control.frontal.designed`` the run's inputs: the
patient and its noise are the simulator's, the law is control's.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from exotraj.control.frontal.controller import FrontalController
from exotraj.control.frontal.designed import DesignedFrontalController, FrontalDesign, HipPatient
from exotraj.control.frontal.designed_loop import ROLL_JOINTS
from exotraj.design.folder import ControllerFileError
from exotraj.simulation.frontal.noise import EMG_NOISE_NM, emg_noise
from exotraj.simulation.frontal.simulator import FrontalInputs

__all__ = ["HIP_NOISE_STREAM", "DesignedFrontal"]

#: The random stream of the hips' EMG noise, beside the scenario's (same seed).
HIP_NOISE_STREAM = 1


@dataclass(frozen=True, slots=True)
class DesignedFrontal:
    """The frontal design for a run: ``design``, and ``hip_intention_nm(t)`` [N m] (2,), hip
    torques the patient intends besides the scenario's foot force (e.g. a slow step to measure
    the admittance)."""

    design: FrontalDesign
    hip_intention_nm: Callable[[float], np.ndarray] | None = None

    def attach(
        self,
        controller: FrontalController,
        inputs,
        clean,
        dyn,
        duration_s: float,
        seed: int | None = None,
    ):
        """(controller, inputs) of a passive-ankle run with the design in single stance.
        ``inputs``: the scenario's (with EMG noise), ``clean``: without; the patient's hip
        intention is the clean foot force read as hip torques plus ``hip_intention_nm`` plus,
        with ``seed``, the EMG noise ``EMG_NOISE_NM`` per hip (module docstring)."""
        names = dyn.robot.joint_names
        held = tuple(n for i, n in enumerate(names) if i not in ROLL_JOINTS)
        if tuple(names[i] for i in ROLL_JOINTS) != self.design.joint_names:
            raise ControllerFileError(
                self.design.source,
                "plant.joint_names",
                list(self.design.joint_names),
                f"the simulated model's roll joints {[names[i] for i in ROLL_JOINTS]}",
            )
        if held != self.design.plant.held_joint_names:
            raise ControllerFileError(
                self.design.source,
                "plant.held_joint_names",
                list(self.design.plant.held_joint_names),
                f"{list(held)}",
            )
        if not controller.passive_ankle:
            raise ControllerFileError(
                self.design.source,
                "ankle",
                "actuated",
                "a passive stance ankle (the design's ankle carries no motor)",
            )
        to_hips = (
            np.diag(self.design.stiffness_nm_rad)
            @ np.linalg.inv(self.design.foot_map)
            / controller.admittance.stiffness_n_m
        )
        noise = None
        if seed is not None:
            noise = emg_noise(
                np.random.default_rng((seed, HIP_NOISE_STREAM)), duration_s, EMG_NOISE_NM, 2
            )
        extra = self.hip_intention_nm

        def intention(t: float) -> np.ndarray:
            c_o = to_hips @ np.asarray(clean.patient_foot_force_n(t), float)
            if extra is not None:
                c_o = c_o + np.asarray(extra(t), float)
            return c_o if noise is None else c_o + noise(t)

        patient = HipPatient(
            intention,
            self.design.muscle_time_constant_s,
            self.design.sample_time_s,
            dyn.model.nv,
        )
        new = DesignedFrontalController(controller, self.design, patient)
        return new, FrontalInputs(
            ankle_disturbance_nm=inputs.ankle_disturbance_nm,
            patient_ankle_nm=inputs.patient_ankle_nm,
            patient_foot_force_n=inputs.patient_foot_force_n,
            patient_joint_nm=patient.torque_nm,
        )
