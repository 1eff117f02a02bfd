"""The parts of one sagittal closed-loop run, built before the 1 kHz loop of
``exotraj.simulation.sagittal.simulator``: plant, patient, estimator, postural loop, inhibitor,
feedforward, the noise of every sample, the rows of what is known in advance, and the primary
law's step (exotraj's own buffered law, or any ``exotraj.control.interface.Controller``)."""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from operator import add as fadd
from operator import sub as fsub

import numpy as np
import pinocchio as pin

from exotraj.control import (
    CartTableEstimator,
    ControllerRunner,
    DiscreteController,
    Inhibitor,
    PostureLoop,
    ReferenceFeedforward,
)
from exotraj.control.interface import Controller, Measurement, Reference
from exotraj.control.sagittal.scheduled import ScheduledController, ScheduledRunner
from exotraj.errors import ExotrajError
from exotraj.model.seat import SEAT_CONTACT_FRAME
from exotraj.simulation.sagittal.patient_model import PatientModel, bell_profile
from exotraj.simulation.sagittal.plant import MultibodyPlant
from exotraj.simulation.sagittal.problem import (
    SimulationProblem,
    SimulationSettings,
    build_controllers,
)

__all__ = [
    "LoopParts",
    "PrimaryStep",
    "build_parts",
    "known_rows",
    "primary_step",
    "row_columns",
    "seat_torque",
]


#: A primary-law step of the loop: (k, row, emg, inhibition level, delta, delta', theta,
#: theta', measured theta, x^, p^) -> theta_o; it leaves the sample's motor command in the
#: feedforward's output buffer (``_native_step``, ``_law_step``).
PrimaryStep = Callable[..., list[float]]


@dataclass(frozen=True, slots=True)
class LoopParts:
    """The loop's parts for one run (``build_parts``): plant, patient, estimator, postural
    loop, inhibitor, feedforward and the primary law's step; the per-sample noise and external
    torque (n_steps, n); ``runner``: exotraj's own law's runner (None for a ``Controller``);
    ``seat_torque`` (n_steps, n): the planned seat force's joint torque -J^T f_seat at the
    reference one motor lag ahead [N m], added to the motor command (None without a seat)."""

    plant: MultibodyPlant
    patient: PatientModel
    estimator: CartTableEstimator
    posture: PostureLoop
    inhibitor: Inhibitor
    feedforward: ReferenceFeedforward
    runner: ControllerRunner | ScheduledRunner | None
    law: Controller | None
    external: np.ndarray
    noise_q: np.ndarray
    noise_v: np.ndarray
    noise_p: np.ndarray
    has_variant: bool
    seat_torque: np.ndarray | None = None


def build_parts(problem: SimulationProblem, settings: SimulationSettings,
                 controller: DiscreteController | ScheduledController | Controller | None,
                 inhibited_controller: DiscreteController | None) -> LoopParts:
    """The plant, patient, law, estimator, postural loop, inhibitor and feedforward of a run,
    reset to the reference's first sample; the noise of every sample drawn."""
    robot, ref = problem.robot, problem.reference
    dt, n_steps, n = ref.dt_s, ref.n_samples, robot.nq
    # the postural loop's offset-rate feedforward is for the default law, whose PD tracks
    # theta_ref + theta_o + delta (``exotraj.control.sagittal.posture``, 2.)
    default_law = controller is None
    if controller is None:
        controller, inhibited_controller = build_controllers(problem, settings)
    law = None if isinstance(controller, DiscreteController | ScheduledController) else controller
    if law is not None and not isinstance(law, Controller):
        raise ExotrajError(f"controller {type(law).__name__}: expected a DiscreteController, a "
                           "ScheduledController or a Controller (reset() and step(measurement, "
                           "reference))")
    if law is not None and inhibited_controller is not None:
        raise ExotrajError("inhibited_controller is the inhibited variant of a "
                           "DiscreteController: a Controller binds the patient itself "
                           "(Measurement.inhibition)")
    if isinstance(controller, DiscreteController | ScheduledController) and (
            abs(controller.dt_s - dt) > 1e-12):
        raise ExotrajError(f"controller sampled every {controller.dt_s} s, the references "
                           f"every {dt} s: they must agree")
    # With an inhibited variant, the inhibitor's level blends the two laws; without one, it
    # ramps the EMG input of the controller down instead.
    has_variant = inhibited_controller is not None or (
        isinstance(controller, ScheduledController) and bool(controller.inhibited))
    rng = np.random.default_rng(settings.seed)
    plant = MultibodyPlant(robot, problem.motor_time_constant_s, dt, problem.seat,
                           ref.angle_rad[0])
    pushes = bell_profile(problem.patient_pushes, robot.joint_names, ref.time_s)
    external = bell_profile(problem.disturbances, robot.joint_names, ref.time_s)
    patient = PatientModel(settings.muscle, problem.intention, pushes, dt, rng)
    runner: ControllerRunner | ScheduledRunner | None = None
    if isinstance(controller, ScheduledController):
        runner = controller.make_runner()
    elif isinstance(controller, DiscreteController):
        runner = ControllerRunner(controller, inhibited_controller)
    estimator = CartTableEstimator(settings.estimator)
    posture = PostureLoop(robot, settings.posture, problem.strategy, problem.support_m, dt,
                          offset_feedforward=default_law)
    inhibitor = Inhibitor(settings.inhibition, problem.support_m, dt)
    feedforward = ReferenceFeedforward(robot)
    noise_q = rng.normal(0.0, settings.angle_noise_rad, (n_steps, n))
    noise_v = rng.normal(0.0, settings.velocity_noise_rad_s, (n_steps, n))
    noise_p = rng.normal(0.0, settings.zmp_noise_m, n_steps)
    com_x = float(robot.com(np.array(ref.angle_rad[0]))[0])
    estimator.reset(com_x)
    posture.reset(com_x)
    if runner is not None:
        runner.reset()
    if law is not None:
        law.reset()
    return LoopParts(plant, patient, estimator, posture, inhibitor, feedforward, runner, law,
                     external, noise_q, noise_v, noise_p, has_variant, seat_torque(problem))


def seat_torque(problem: SimulationProblem) -> np.ndarray | None:
    """-J_seat(theta_ref)^T f_seat,ref [N m], (n_steps, n), one motor lag ahead (as the
    feedforward): the joint torque the planned seat force takes off the motors; None without
    a seat or a planned seat force."""
    ref, robot = problem.reference, problem.robot
    if problem.seat is None or ref.seat_force_n is None:
        return None
    lead = int(round(problem.motor_time_constant_s / ref.dt_s))
    ahead = np.minimum(np.arange(ref.n_samples) + lead, ref.n_samples - 1)
    data = robot.model.createData()
    frame = robot.frame_id(SEAT_CONTACT_FRAME)
    torque = np.zeros((ref.n_samples, robot.nq))
    for k in np.flatnonzero(np.any(ref.seat_force_n[ahead] != 0.0, axis=1)):
        jac = pin.computeFrameJacobian(robot.model, data, ref.angle_rad[ahead[k]], frame,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        torque[k] = -jac.T @ ref.seat_force_n[ahead[k]]
    return torque


def known_rows(problem: SimulationProblem, parts: LoopParts) -> np.ndarray:
    """Everything a sample reads that is known in advance, one row per sample, read as one
    list of floats: the n-joint arithmetic of a sample runs on Python floats (a NumPy
    operation on three elements costs ~0.3 us, the same float arithmetic ~30 ns, reading a
    row as a list ~0.2 us). The row: [x_r, x'_r, p_r, ZMP noise | theta_ref | theta'_ref |
    theta_ref - n_theta, theta'_ref - n_theta' (what the joint sensors make of the reference
    error: theta_ref - (theta + n_theta) = (theta_ref - n_theta) - theta) | theta_ref,
    theta'_ref, theta''_ref one lag ahead | y_o of a patient who never acts (C_o = 0: his
    EMG is the noise, known in advance)]; column offsets ``row_columns``.

    The feedforward (``ReferenceFeedforward``: RNEA at the commanded posture + the
    reference's damping torque) anticipates the motor lag: the reference one lag ahead."""
    ref, n = problem.reference, problem.robot.nq
    n_steps = ref.n_samples
    lead = int(round(problem.motor_time_constant_s / ref.dt_s))
    ahead = np.minimum(np.arange(n_steps) + lead, n_steps - 1)
    ref_q, ref_v = ref.angle_rad, ref.velocity_rad_s
    emg_known = parts.patient.emg_log if parts.patient.idle else np.zeros((n_steps, n))
    return np.hstack([ref.com_x_m[:, :1], ref.com_vel_x_m_s[:, :1], ref.zmp_plan_x_m[:, :1],
                      parts.noise_p[:, None], ref_q, ref_v, ref_q - parts.noise_q,
                      ref_v - parts.noise_v, ref_q[ahead], ref_v[ahead],
                      ref.acceleration_rad_s2[ahead], emg_known])


def row_columns(n: int) -> tuple[int, int, int, int, int]:
    """Where theta_ref, theta'_ref, the measured-reference part, the lagged reference and the
    idle EMG start in a ``known_rows`` row."""
    return 4, 4 + n, 4 + 2 * n, 4 + 4 * n, 4 + 7 * n


def primary_step(problem: SimulationProblem, parts: LoopParts) -> PrimaryStep:
    """The run's primary step: exotraj's own law's runner, or the ``Controller``."""
    if parts.runner is not None:
        return _native_step(parts, parts.runner, problem.robot.nq)
    if parts.law is not None:
        return _law_step(problem, parts, parts.law)
    raise ExotrajError("a run needs a primary law")  # build_parts always makes one


def _native_step(parts: LoopParts, runner: ControllerRunner | ScheduledRunner, n: int
                 ) -> PrimaryStep:
    """The primary step of exotraj's own law (a ``ControllerRunner`` / ``ScheduledRunner``):
    inputs [gain y_o, theta_ref + delta - theta, theta'_ref + delta' - theta'] (the sensor
    noise is in the reference part of the row), then u = sat(u_m + tau_ff + D theta'_ref),
    the feedforward at the commanded posture theta_ref + delta + theta_o with the law's new
    theta_o. Floats are written into the NumPy buffers the law and the feedforward read
    through the buffer protocol (``struct.pack_into``: ~0.2 us, assigning a list ~0.4 us)."""
    feedforward = parts.feedforward
    _, _, i_meas, i_ff, i_emg = row_columns(n)
    inputs = runner.inputs  # [y_o, angle errors, velocity errors], read by runner.step()
    outputs = runner.outputs  # [u_m, theta_o], overwritten in place by every runner.step()
    # [theta_ref, theta'_ref, theta''_ref (ahead), delta, u_m, theta_o] -> the saturated
    # motor command, overwritten in place by every evaluate()
    # (memoryview: NumPy's stubs declare ndarray a Buffer only for Python >= 3.12)
    feedforward_inputs = memoryview(feedforward.inputs)  # type: ignore[arg-type]
    write_feedforward = struct.Struct(f"{feedforward.inputs.size}d").pack_into
    write_inputs = struct.Struct(f"{inputs.size}d").pack_into
    inputs_buffer = memoryview(inputs)  # type: ignore[arg-type]
    runner_step, feedforward_command = runner.step, feedforward.evaluate
    has_variant, set_inhibition = parts.has_variant, runner.set_inhibition
    seat = parts.seat_torque

    def step(k, row, emg, level, delta, delta_rate, q, v, theta_m, x_hat, p_hat):
        if has_variant:
            if level != runner.inhibition:
                set_inhibition(level)
        else:
            gain = 1.0 - level
            if gain != 1.0:
                emg = [gain * e for e in emg]
        errors = map(fsub, map(fadd, row[i_meas:i_ff], delta + delta_rate),
                     q.tolist() + v.tolist())
        write_inputs(inputs_buffer, 0, *emg, *errors)
        runner_step()  # updates the outputs y = [u_m, theta_o] in place
        y = outputs.tolist()
        if seat is not None:  # the seat carries its planned share: the motors do not
            y[:n] = map(fadd, y[:n], seat[k].tolist())
        write_feedforward(feedforward_inputs, 0, *row[i_ff:i_emg], *delta, *y)
        feedforward_command()
        return y[n:]  # theta_o: what the next postural step sees

    return step


def _law_step(problem: SimulationProblem, parts: LoopParts, law: Controller) -> PrimaryStep:
    """The primary step of a ``Controller``: it is given the sample's ``Measurement``
    (encoders with their noise, the EMG, the Kalman filter's x^ and p^, the inhibitor's
    level) and ``Reference`` (theta_ref + delta, theta'_ref + delta', the feedforward at
    theta_ref + delta one motor lag ahead); its command is saturated at the motor limits. It
    has no compliant offset theta_o (zero for the postural loop)."""
    robot, time_s = problem.robot, problem.reference.time_s
    n = robot.nq
    i_q, i_v, i_meas, i_ff, i_emg = row_columns(n)
    noise_v, feedforward = parts.noise_v, parts.feedforward
    command, limit = feedforward.output, np.asarray(robot.max_torque_nm, dtype=float)
    zeros = [0.0] * n

    def step(k, row, emg, level, delta, delta_rate, q, v, theta_m, x_hat, p_hat):
        t = float(time_s[k])
        tau_ff = feedforward(np.add(row[i_ff:i_ff + n], delta),
                             np.array(row[i_ff + n:i_ff + 2 * n]),
                             np.array(row[i_ff + 2 * n:i_emg]))
        if parts.seat_torque is not None:
            tau_ff = tau_ff + parts.seat_torque[k]
        reference = Reference(t, np.add(row[i_q:i_v], delta),
                              np.add(row[i_v:i_meas], delta_rate), tau_ff)
        measurement = Measurement(t, theta_m, v + noise_v[k], emg, x_hat, p_hat, level)
        u = np.asarray(law.step(measurement, reference), dtype=float)
        if u.shape != (n,) or not np.all(np.isfinite(u)):
            raise ExotrajError(f"{type(law).__name__}.step at {t:.3f} s returned {u!r}: "
                               f"expected {n} finite motor torques [N m] {robot.joint_names}")
        np.clip(u, -limit, limit, out=command)
        return zeros

    return step
