"""The closed loop of Fig. 19: plant + patient + primary loop + postural loop + inhibitor.

Each control sample (1 kHz by default) of ``simulate``:

1. the patient model gives C_o and its EMG y_o; the disturbance t is read; both are held
   over the sample;
2. the plant's acceleration at the sample gives the ground reaction and the ZMP from the
   dynamics (``exotraj.simulation.sagittal.plant``); if the ZMP has left the support region the
   footplate would tip: the run stops there and reports when and which way;
3. the sensors: joint angles and velocities (encoder noise), the ZMP (force-sensor noise), the
   COG from the kinematics of the measured angles;
4. the Kalman filter estimates the COG state and the ZMP; the inhibitor watches p^; the
   postural loop (when on) gives delta theta_ref from the preview reference; a posture-scheduled
   controller (``exotraj.control.sagittal.scheduled``) sets its blend weights from the measured
   angles;
5. the primary controller (``DiscreteController``) gets [inhibitor gain x y_o, theta_ref +
   delta - theta, theta'_ref + delta' - theta'] and adds the reference feedforward at the
   commanded posture theta_ref + delta + theta_o; the command is saturated at the motor limits.
   Any other law (``exotraj.control.interface.Controller``) is stepped instead with the
   sample's ``Measurement`` and ``Reference`` and returns the motor command itself;
6. the plant is integrated over the sample (RK4, motor lag exact, command held).

The loop makes no unbuffered CasADi call (``f(numpy)`` costs ~20 us): the postural loop's
joint-space step and the feedforward with the saturated command are buffered CasADi
functions, one call each; the n-joint arithmetic around them runs on Python floats.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.control import DiscreteController
from exotraj.control.interface import Controller
from exotraj.control.sagittal.scheduled import ScheduledController
from exotraj.control.supervisor import SupervisorSettings
from exotraj.simulation.sagittal.control_step import (
    ControlStep,
    WholeStep,
    python_control_step,
)
from exotraj.simulation.sagittal.faults import inject_fault
from exotraj.simulation.sagittal.loop_parts import LoopParts, build_parts, known_rows, row_columns
from exotraj.simulation.sagittal.problem import (
    INHIBITED_STIFFNESS_FACTOR,
    INHIBITED_VISCOSITY_FACTOR,
    SimulationProblem,
    SimulationSettings,
    build_controllers,
)
from exotraj.simulation.sagittal.result import SimulationResult
from exotraj.simulation.sagittal.safe_stop import StopRecord, self_test_run, supervised

__all__ = [
    "INHIBITED_STIFFNESS_FACTOR",
    "INHIBITED_VISCOSITY_FACTOR",
    "PROGRESS_SAMPLES",
    "SimulationProblem",
    "SimulationSettings",
    "build_controllers",
    "simulate",
]

#: ``progress`` is told the fraction done every this many samples (0.5 s at 1 kHz).
PROGRESS_SAMPLES = 500


@dataclass(frozen=True, slots=True)
class _Run:
    """What the loop logged (``_run_loop``): per-sample lists up to sample ``k`` (the last),
    where and which way equilibrium was lost (None: kept)."""

    k: int
    angle: list
    velocity: list
    motor: list
    delta: list[float]
    offset: list[float]
    zmp: list[float]
    zmp_est: list[float]
    fx: list[float]
    fz: list[float]
    cx: list[float]
    cz: list[float]
    inhibited: list[bool]
    lost_at_s: float | None
    direction: str | None


def simulate(problem: SimulationProblem, settings: SimulationSettings | None = None,
             controller: DiscreteController | ScheduledController | Controller | None = None,
             inhibited_controller: DiscreteController | None = None,
             progress: Callable[[float], None] | None = None,
             step: WholeStep | None = None) -> SimulationResult:
    """Run the closed loop (module docstring). ``controller`` replaces the default primary law:
    exotraj's own (the designed H-infinity ``DiscreteController``, with its
    ``inhibited_controller``, or a ``ScheduledController``: its weights are set every sample
    from the measured joint angles, before the primary step; sampled at the reference's rate)
    or any ``exotraj.control.interface.Controller``, stepped every sample with the
    ``Measurement`` and the ``Reference`` (``_law_step``). ``progress``: told the fraction of
    the run done (0..1) every ``PROGRESS_SAMPLES`` samples and at the end. ``step``: the whole
    control step in place of the loop's Python parts (3.-5.; ``exotraj.simulation.sagittal.
    compiled_step``: the compiled C step), bound to the run's parts."""
    settings = settings or SimulationSettings()
    parts = inject_fault(problem, settings,  # settings.fault: exotraj.simulation.faults
                         build_parts(problem, settings, controller, inhibited_controller))
    if settings.supervisor:  # the motors' self-test: SelfTestRefused before the start
        self_test_run(problem, parts)
    start = time.perf_counter()  # the per-run preparation below is timed with the loop
    rows = known_rows(problem, parts)
    control = (python_control_step(problem, settings, parts) if step is None
               else step.bind(problem, settings, parts))
    record = StopRecord()
    if settings.supervisor:  # the watch rides on the control step: none when it is off
        spec = (SupervisorSettings(encoder_noise_rad=settings.angle_noise_rad)
                if settings.angle_noise_rad > 0 else None)  # the encoders' specification
        control, record = supervised(problem, parts, rows, control, spec)
    run = _run_loop(problem, settings, parts, rows, progress, control)
    return _result(problem, settings, parts, run, start, record)


def _new_logs(n_steps: int) -> tuple[list, ...]:
    """The loop's logs: references to each sample's (new) angle, velocity and motor arrays;
    delta and theta_o appended flat; the scalars (ZMP, its estimate, F_x, F_z, COG x, z,
    inhibitor on) into preallocated lists (a list store is ~30 ns)."""
    return ([None] * n_steps, [None] * n_steps, [None] * n_steps, [], [],
            [0.0] * n_steps, [0.0] * n_steps, [0.0] * n_steps, [0.0] * n_steps,
            [0.0] * n_steps, [0.0] * n_steps, [False] * n_steps)


def _run_loop(problem: SimulationProblem, settings: SimulationSettings, parts: LoopParts,
              rows: np.ndarray, progress: Callable[[float], None] | None,
              control: ControlStep | None = None) -> _Run:
    """The 1 kHz loop (module docstring, 1.-6.), every per-sample call bound to a local;
    ``control``: the sample's control computation, 3.-5. (``exotraj.simulation.sagittal.
    control_step``; None: the loop's own Python parts), with the supervisor's watch when it
    is on (``safe_stop.supervised``: chosen once, before the loop)."""
    robot, ref = problem.robot, problem.reference
    n_steps, n = ref.n_samples, robot.nq
    _, _, _, _, i_emg = row_columns(n)
    model, meas_data = robot.model, robot.model.createData()
    lo, hi = problem.support_m
    q, v = np.array(ref.angle_rad[0]), np.array(ref.velocity_rad_s[0])
    motor = pin.computeGeneralizedGravity(model, meas_data, q) + (  # at rest, seat's share off
        0.0 if parts.seat_torque is None else parts.seat_torque[0])
    stop_on_loss, idle, external, noise_q = (settings.stop_on_loss, parts.patient.idle,
                                             parts.external, parts.noise_q)
    (angle_log, velocity_log, motor_log, delta_log, offset_log, zmp_log, est_log, fx_log, fz_log,
     cx_log, cz_log, inh_log) = _new_logs(n_steps)
    log_delta, log_offset = delta_log.extend, offset_log.extend
    zeros = [0.0] * n
    other, total, theta_m = np.zeros(n), np.zeros(n), np.zeros(n)
    lost_at, direction = None, None
    plant, command = parts.plant, parts.feedforward.output
    acceleration, ground_reaction, plant_step = (plant.acceleration, plant.ground_reaction,
                                                 plant.step)
    patient_step = parts.patient.step
    control = control or python_control_step(problem, settings, parts)
    add = np.add
    report_at = PROGRESS_SAMPLES if progress is not None else -1
    k = 0
    for k in range(n_steps):  # noqa: B007 - k is used after the loop
        row = rows[k].tolist()
        if idle:
            other = external[k]
            emg = row[i_emg:]
        else:
            torque_o, emg_now = patient_step(k, v)
            add(torque_o, external[k], out=other)
            emg = emg_now.tolist()
        add(motor, other, out=total)
        a = acceleration(q, v, total)
        zmp, fx, fz, cx, cz = ground_reaction(q, v, a, total.item(0))
        # q, v and motor are new arrays every sample (``MultibodyPlant.step``)
        angle_log[k], velocity_log[k], motor_log[k] = q, v, motor
        cx_log[k], cz_log[k], fx_log[k], fz_log[k], zmp_log[k] = cx, cz, fx, fz, zmp
        if stop_on_loss and plant.tips(zmp, lo, hi):
            lost_at, direction = float(ref.time_s[k]), "backward" if zmp < lo else "forward"
            est_log[k] = est_log[k - 1] if k else zmp
            log_delta(zeros)
            log_offset(zeros)
            break
        add(q, noise_q[k], out=theta_m)  # the encoders
        _, _, est_log[k], inh_log[k], delta, offset, _, _ = control(
            k, row, emg, q, v, theta_m, plant.whole_zmp_m + row[3], plant.seated)
        log_delta(delta)
        log_offset(offset)
        q, v, motor = plant_step(q, v, motor, command, other, a)
        if k == report_at:
            progress(k / n_steps)  # type: ignore[misc]
            report_at += PROGRESS_SAMPLES
    if progress is not None:
        progress(1.0)
    return _Run(k, angle_log, velocity_log, motor_log, delta_log, offset_log, zmp_log, est_log,
                fx_log, fz_log, cx_log, cz_log, inh_log, lost_at, direction)


def _result(problem: SimulationProblem, settings: SimulationSettings, parts: LoopParts, run: _Run,
            start: float, record: StopRecord) -> SimulationResult:
    """The logs of ``run`` as a ``SimulationResult`` (up to the sample where it stopped)."""
    ref, robot, n, m = problem.reference, problem.robot, problem.robot.nq, run.k + 1
    angle_arr, velocity_arr, motor_arr = (np.array(log[:m]) for log in (run.angle, run.velocity,
                                                                          run.motor))
    delta_arr = np.array(run.delta).reshape(m, n)
    offset_arr = np.array(run.offset).reshape(m, n)
    wall = time.perf_counter() - start
    simulated = float(ref.time_s[run.k]) + (ref.dt_s if run.lost_at_s is None else 0.0)
    return SimulationResult(
        exercise=problem.exercise, scenario=problem.scenario, references=ref.kind,
        joint_names=robot.joint_names, support_m=problem.support_m,
        posture_control=settings.posture_control, inhibitor=settings.inhibitor,
        strategy=problem.strategy, time_s=ref.time_s[:m], angle_rad=angle_arr,
        velocity_rad_s=velocity_arr, motor_torque_nm=motor_arr,
        patient_torque_nm=parts.patient.torque_log[:m], emg_nm=parts.patient.emg_log[:m],
        external_torque_nm=parts.external[:m], reference_angle_rad=ref.angle_rad[:m],
        delta_rad=delta_arr, offset_rad=offset_arr,
        com_m=np.column_stack([run.cx[:m], run.cz[:m]]),
        zmp_x_m=np.array(run.zmp[:m])[:, None], zmp_est_x_m=np.array(run.zmp_est[:m])[:, None],
        zmp_ref_x_m=ref.zmp_ref_x_m[:m], zmp_plan_x_m=ref.zmp_plan_x_m[:m],
        com_ref_x_m=ref.com_x_m[:m],
        ground_force_n=np.column_stack([run.fx[:m], run.fz[:m]]),
        inhibitor_on=np.array(run.inhibited[:m], dtype=bool),
        lost_at_s=run.lost_at_s, lost_direction=run.direction,
        seat_contact=None if parts.plant.seat is None else np.array(parts.plant.seat.log)[:m],
        real_time_factor=simulated / wall if wall > 0 else float("inf"), seed=settings.seed,
        fault="" if settings.fault is None else settings.fault.label,
        supervisor=settings.supervisor, stopped_at_s=record.stopped_at_s,
        stop_reason=record.reason, stop_settled_at_s=record.settled_at_s,
    )
