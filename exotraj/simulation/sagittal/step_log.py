"""The compiled step's inputs recorded from a Python closed-loop run: ``record_step_log``.

The sagittal loop (``exotraj.simulation.sagittal.simulator``) is run as ``simulate`` runs it,
with two of its parts replaced by recording twins (the same classes, the same numbers: they
only keep what they are given): the estimator keeps the force sensors' ZMP of each sample,
the postural loop whether the seat held the patient. With the run's own encoder noise and the
plan's rows this gives, per sample, the measurement m and the reference r of the compiled
step (``exotraj.control.compiled.layout``), and the spec (``step_spec``) of the laws that ran.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Sequence

import numpy as np

from exotraj.control.compiled.log import StepLog
from exotraj.control.compiled.spec import StepSpec
from exotraj.control.sagittal.estimator import CartTableEstimator
from exotraj.control.sagittal.posture import PostureLoop
from exotraj.control.sagittal.primary import DiscreteController
from exotraj.errors import ExotrajError
from exotraj.simulation.sagittal.loop_parts import build_parts, known_rows, row_columns
from exotraj.simulation.sagittal.problem import (
    SimulationProblem,
    SimulationSettings,
    build_controllers,
)
from exotraj.simulation.sagittal.result import SimulationResult
from exotraj.simulation.sagittal.safe_stop import StopRecord
from exotraj.simulation.sagittal.simulator import _result, _run_loop

__all__ = ["record_step_log", "reference_hash", "step_spec"]


def step_spec(problem: SimulationProblem, settings: SimulationSettings,
              controller: DiscreteController | None = None,
              inhibited_controller: DiscreteController | None = None,
              plan_hash: str = "") -> StepSpec:
    """The compiled step's parts for ``problem`` run with ``settings`` and the primary law
    ``controller`` (None: the default admittance pair, as ``simulate`` builds it)."""
    default_law = controller is None
    if controller is None:
        controller, inhibited_controller = build_controllers(problem, settings)
    return StepSpec(problem.robot, controller, inhibited_controller, settings.estimator,
                    settings.inhibition, settings.posture, problem.strategy, problem.support_m,
                    settings.posture_control, settings.inhibitor,
                    offset_feedforward=default_law, plan_hash=plan_hash)


class _RecordingEstimator(CartTableEstimator):
    """``CartTableEstimator`` that keeps the ZMP measurement of every update [m]."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.zmp_m: list[float] = []

    def update(self, com_x_m: float, zmp_x_m: float,
               com_z_m: float) -> tuple[float, float, float, float]:
        self.zmp_m.append(zmp_x_m)
        return super().update(com_x_m, zmp_x_m, com_z_m)


class _RecordingPosture(PostureLoop):
    """``PostureLoop`` that keeps, per sample, whether the seat held the patient."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.seated: list[bool] = []

    def hold(self, x_hat: float, zeros: list[float]) -> tuple[list[float], list[float]]:
        self.seated.append(True)
        return super().hold(x_hat, zeros)

    def advance(self, x_r: float, xd_r: float, p_r: float, x_hat: float, p_hat: float,
                theta_ref: Sequence[float], theta_ref_rate: Sequence[float],
                theta_offset: Sequence[float]) -> tuple[list[float], list[float]]:
        self.seated.append(False)
        return super().advance(x_r, xd_r, p_r, x_hat, p_hat, theta_ref, theta_ref_rate,
                               theta_offset)


def record_step_log(problem: SimulationProblem, settings: SimulationSettings | None = None,
                    controller: DiscreteController | None = None,
                    inhibited_controller: DiscreteController | None = None
                    ) -> tuple[StepLog, SimulationResult]:
    """(the step log, the ``SimulationResult``) of the Python closed loop on ``problem``
    (module docstring); the postural loop must be on (it tells when the seat holds)."""
    settings = settings or SimulationSettings()
    if not settings.posture_control:
        raise ExotrajError("record_step_log: the postural loop must be on")
    parts = build_parts(problem, settings, controller, inhibited_controller)
    robot, ref = problem.robot, problem.reference
    com_x = float(robot.com(np.array(ref.angle_rad[0]))[0])
    estimator = _RecordingEstimator(settings.estimator)
    estimator.reset(com_x)
    posture = _RecordingPosture(robot, settings.posture, problem.strategy, problem.support_m,
                                ref.dt_s, offset_feedforward=controller is None)
    posture.reset(com_x)
    parts = dataclasses.replace(parts, estimator=estimator, posture=posture)
    start = time.perf_counter()
    rows = known_rows(problem, parts)
    run = _run_loop(problem, settings, parts, rows, None)  # a log: no supervisor
    result = _result(problem, settings, parts, run, start, StopRecord())
    count = len(estimator.zmp_m)
    n = robot.nq
    _, _, _, i_ff, i_emg = row_columns(n)
    angle = np.array(run.angle[:count]) + parts.noise_q[:count]
    velocity = np.array(run.velocity[:count]) + parts.noise_v[:count]
    emg = np.asarray(parts.patient.emg_log)[:count]
    seated = np.array(posture.seated, dtype=float)[:, None]
    m = np.hstack([angle, velocity, emg, np.array(estimator.zmp_m)[:, None], seated])
    seat = np.zeros((count, n)) if parts.seat_torque is None else parts.seat_torque[:count]
    r = np.hstack([rows[:count, :3], ref.angle_rad[:count], ref.velocity_rad_s[:count],
                   rows[:count, i_ff:i_emg], seat])
    return StepLog(ref.time_s[:count], m, r), result


def reference_hash(problem: SimulationProblem) -> str:
    """SHA-256 of the references a step follows (the plan's samples: time, joint angles,
    rates, accelerations, COG and ZMP references, planned seat force) and its model."""
    ref = problem.reference
    digest = hashlib.sha256()
    arrays = (ref.time_s, ref.angle_rad, ref.velocity_rad_s, ref.acceleration_rad_s2,
              ref.com_x_m, ref.com_vel_x_m_s, ref.zmp_plan_x_m, ref.seat_force_n)
    for array in arrays:
        if array is not None:
            digest.update(np.ascontiguousarray(array, dtype=float).tobytes())
    digest.update(repr(problem.robot.joint_names).encode())
    return digest.hexdigest()
