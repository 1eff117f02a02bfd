"""What the compiled sagittal step is made of: ``StepSpec``, the run-time law's parts (the
primary 2-DOF law with its inhibited variant, the estimator, the inhibitor, the postural loop)
with their settings, and the hashes the generated C carries."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from exotraj.control.compiled.layout import StepLayout
from exotraj.control.sagittal.estimator import EstimatorSettings
from exotraj.control.sagittal.inhibitor import InhibitorSettings
from exotraj.control.sagittal.posture import STRATEGY_WEIGHTS, PostureGains
from exotraj.control.sagittal.primary import DiscreteController
from exotraj.errors import DesignError
from exotraj.model import Robot

__all__ = ["StepSpec"]


@dataclass(frozen=True, slots=True, eq=False)
class StepSpec:
    """The parts of one sagittal control step, as the closed loop runs them.

    nominal, inhibited: the primary law and its inhibited variant (None: the inhibitor ramps
    the EMG input down by 1 - s instead); estimator, inhibition, posture: the settings of the
    Kalman filter, the inhibitor and the postural loop; strategy: "ankle" or "hip";
    support_m: the footplate's support region along x [m]; posture_control, inhibitor: the
    loops on; offset_feedforward: the postural loop's theta'_o feedforward (the default law:
    True; a designed law: False, ``exotraj.control.sagittal.posture``); plan_hash: the SHA-256
    of the plan the step follows ("" if none)."""

    robot: Robot
    nominal: DiscreteController
    inhibited: DiscreteController | None
    estimator: EstimatorSettings
    inhibition: InhibitorSettings
    posture: PostureGains
    strategy: str
    support_m: tuple[float, float]
    posture_control: bool = True
    inhibitor: bool = True
    offset_feedforward: bool = True
    plan_hash: str = ""

    def __post_init__(self) -> None:
        n = self.robot.nq
        if self.strategy not in STRATEGY_WEIGHTS:
            raise DesignError(f"StepSpec.strategy = {self.strategy!r}: expected one of "
                              f"{sorted(STRATEGY_WEIGHTS)}")
        if len(self.nominal.input_names) != 3 * n or len(self.nominal.output_names) != 2 * n:
            raise DesignError("StepSpec.nominal: expected the primary law's 3 n inputs and "
                              "2 n outputs")
        if self.inhibited is not None and self.inhibited.A.shape != self.nominal.A.shape:
            raise DesignError("StepSpec.inhibited: expected the nominal law's shapes")
        for name, dt in (("estimator", self.estimator.dt_s), ("nominal", self.nominal.dt_s)):
            if abs(dt - self.nominal.dt_s) > 1e-15:
                raise DesignError(f"StepSpec.{name}: sampled every {dt} s, the law every "
                                  f"{self.nominal.dt_s} s")

    @property
    def dt_s(self) -> float:
        """The control period [s]."""
        return self.nominal.dt_s

    @property
    def layout(self) -> StepLayout:
        return StepLayout(self.robot.nq, self.nominal.n_states)

    @property
    def design_hash(self) -> str:
        """SHA-256 of everything the step's numbers come from: the laws' matrices, the
        settings, the robot's inertias, ranges and motor limits."""
        digest = hashlib.sha256()
        laws = [self.nominal] + ([self.inhibited] if self.inhibited is not None else [])
        for law in laws:
            for matrix in (law.A, law.B, law.C, law.D):
                digest.update(np.ascontiguousarray(matrix, dtype=float).tobytes())
        model = self.robot.model
        for i in range(model.njoints):
            digest.update(np.asarray(model.inertias[i].toDynamicParameters()).tobytes())
            digest.update(np.asarray(model.jointPlacements[i].homogeneous).tobytes())
        for array in (self.robot.lower_rad, self.robot.upper_rad, self.robot.max_torque_nm,
                      self.robot.damping_nms_rad):
            digest.update(np.asarray(array, dtype=float).tobytes())
        settings = [repr(s) for s in (self.estimator, self.inhibition, self.posture)]
        digest.update(json.dumps([settings, self.strategy, list(self.support_m),
                                  self.posture_control, self.inhibitor,
                                  self.offset_feedforward, self.dt_s]).encode())
        return digest.hexdigest()
