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
   commanded posture theta_ref + delta + theta_o; the command is saturated at the motor limits;
6. the plant is integrated over the sample (RK4, motor lag exact, command held).

The loop makes no unbuffered CasADi call (``f(numpy)`` costs ~20 us): the postural loop's
joint-space step and the feedforward with the saturated command are buffered CasADi
functions, one call each; the n-joint arithmetic around them runs on Python floats.
"""

from __future__ import annotations

import dataclasses
import struct
import time
from dataclasses import dataclass, field
from operator import add as fadd
from operator import sub as fsub

import numpy as np
import pinocchio as pin

from exotraj.control import (
    AdmittanceDesign,
    CartTableEstimator,
    ControllerRunner,
    DiscreteController,
    EstimatorSettings,
    Inhibitor,
    InhibitorSettings,
    PostureGains,
    PostureLoop,
    ReferenceFeedforward,
    design_admittance_controller,
)
from exotraj.control.sagittal.scheduled import ScheduledController, ScheduledRunner
from exotraj.errors import ExotrajError
from exotraj.model import Robot
from exotraj.simulation.sagittal.patient_model import (
    BellTorque,
    MuscleSettings,
    PatientModel,
    bell_profile,
)
from exotraj.simulation.sagittal.plant import MultibodyPlant
from exotraj.simulation.sagittal.references import SimulationReference
from exotraj.simulation.sagittal.result import SimulationResult

__all__ = ["SimulationProblem", "SimulationSettings", "build_controllers", "simulate"]


@dataclass(frozen=True, slots=True)
class SimulationProblem:
    """What to simulate: the model, the references, the compliance the therapist set, the
    patient's intention and pushes, external torque disturbances, the support region;
    design_postures_rad: where the default primary PD is designed (averaged; [rad] each,
    ``AdmittanceDesign.design_postures_rad``; empty: the settings' own design posture)."""

    robot: Robot
    reference: SimulationReference
    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    support_m: tuple[float, float]
    strategy: str
    motor_time_constant_s: float = 0.01
    intention: str = "follow"
    patient_pushes: tuple[BellTorque, ...] = ()
    disturbances: tuple[BellTorque, ...] = ()
    exercise: str = ""
    scenario: str = "nominal"
    design_postures_rad: tuple[tuple[float, ...], ...] = ()


@dataclass(frozen=True, slots=True)
class SimulationSettings:
    """How to simulate. Sensor noise std: angle_noise_rad [rad], velocity_noise_rad_s
    [rad/s], zmp_noise_m [m]; seed: of every noise generator; stop_on_loss: end the run when
    the ZMP leaves the support region."""

    posture_control: bool = True
    inhibitor: bool = True
    posture: PostureGains = field(default_factory=PostureGains)
    estimator: EstimatorSettings = field(default_factory=EstimatorSettings)
    inhibition: InhibitorSettings = field(default_factory=InhibitorSettings)
    admittance: AdmittanceDesign = field(default_factory=AdmittanceDesign)
    muscle: MuscleSettings = field(default_factory=MuscleSettings)
    angle_noise_rad: float = 1e-4
    velocity_noise_rad_s: float = 2e-3
    zmp_noise_m: float = 3e-3
    seed: int = 0
    stop_on_loss: bool = True


#: How much stiffer the admittance is while the inhibitor is on [-] ([0117]).
INHIBITED_STIFFNESS_FACTOR = 3.0
#: How much more viscous it is then [-]: by the same factor, so the admittance's time
#: constant beta_o / k_o (how fast theta_o follows the EMG) is unchanged and the inhibition
#: only scales theta_o down. It grew by the square root of the stiffness factor before (to
#: keep a virtual-inertia admittance critically damped), which made the inhibited admittance
#: sqrt(3) faster (0.058 instead of 0.1 s with the soft ankle): the inhibitor, tripped
#: near the heel edge while the patient releases an ankle push, then pulled the returning
#: ankle back faster, and the body's backward acceleration cost the heel margin (measured,
#: ankle push in quiet standing: ZMP min -48.1 mm with the square root, -42.6 mm without
#: the inhibitor, -43.1 mm with this factor).
INHIBITED_VISCOSITY_FACTOR = INHIBITED_STIFFNESS_FACTOR


def build_controllers(problem: SimulationProblem, settings: SimulationSettings
                      ) -> tuple[DiscreteController, DiscreteController]:
    """The default primary law, nominal and inhibited ([0117]: near the limits, bind the
    patient by stiffening the admittance). Inhibited, the admittance is
    ``INHIBITED_STIFFNESS_FACTOR`` stiffer and ``INHIBITED_VISCOSITY_FACTOR`` more viscous
    (the same time constant): the patient's offset theta_o shrinks to a third
    of what the same EMG would give, continuously, as the inhibitor's smooth level blends the
    two laws (``ControllerRunner.set_inhibition``, ``InhibitorSettings.ramp_s``); the postural
    loop sees the same theta_o (it corrects the commanded posture theta_ref + theta_o +
    delta), so the knee and hip give back their compensation as the ankle returns. The EMG
    cancellation -y_o stays live, so the patient's torque still does not reach the ankle
    torque (the ZMP).

    What was measured in the ankle-push scenario (postural loop on, keyframe references): a
    switch in one sample (freezing theta_o, cutting the EMG input, or the 3x stiffness) loses
    equilibrium backward 30 ms later; a 0.1 s ramp too; the 0.3 s ramp keeps it (ZMP min
    -36 mm against -38 mm without the inhibitor; at 40 N m -46 mm, where without it the run
    is lost, over four seeds). A "frozen" offset (a large viscosity, theta_o
    decaying with a 0.5-1 s time constant) fails: stopping the returning ankle accelerates
    the body forward, which moves the ZMP behind the heel. (These numbers predate the
    postural loop's offset-rate feedforward: with it the 35 N m push in the keyframe cycle
    no longer reaches the inhibitor's band, ZMP min -20 mm during the push; at 45 N m it
    trips it at 1.85 s, ZMP min -36.8 mm against -36.6 mm without the inhibitor.)"""
    k, beta = problem.stiffness_nm_rad, problem.viscosity_nms_rad
    factor = INHIBITED_STIFFNESS_FACTOR
    design = settings.admittance
    if (problem.design_postures_rad and not design.design_postures_rad
            and design.design_posture_rad is None):
        design = dataclasses.replace(design, design_postures_rad=problem.design_postures_rad)
    nominal = design_admittance_controller(problem.robot, k, beta, design)
    stiff = design_admittance_controller(problem.robot, np.asarray(k) * factor,
                                         np.asarray(beta) * INHIBITED_VISCOSITY_FACTOR,
                                         design)
    return nominal, stiff


def simulate(problem: SimulationProblem, settings: SimulationSettings | None = None,
             controller: DiscreteController | ScheduledController | None = None,
             inhibited_controller: DiscreteController | None = None) -> SimulationResult:
    """Run the closed loop (module docstring). ``controller`` replaces the default primary law
    (e.g. the designed H-infinity controller, or a ``ScheduledController``: its weights are set
    every sample from the measured joint angles, before the primary step); it must be sampled
    at the reference's rate."""
    settings = settings or SimulationSettings()
    robot, ref = problem.robot, problem.reference
    dt, n_steps, n = ref.dt_s, ref.n_samples, robot.nq
    # the postural loop's offset-rate feedforward is for the default law, whose PD tracks
    # theta_ref + theta_o + delta (``exotraj.control.sagittal.posture``, 2.)
    default_law = controller is None
    if controller is None:
        controller, inhibited_controller = build_controllers(problem, settings)
    # With an inhibited variant, the inhibitor's level blends the two laws; without one, it
    # ramps the EMG input of the controller down instead.
    scheduled = isinstance(controller, ScheduledController)
    has_variant = inhibited_controller is not None or (
        isinstance(controller, ScheduledController) and bool(controller.inhibited))
    if abs(controller.dt_s - dt) > 1e-12:
        raise ExotrajError(f"controller sampled every {controller.dt_s} s, the references "
                           f"every {dt} s: they must agree")
    rng = np.random.default_rng(settings.seed)
    plant = MultibodyPlant(robot, problem.motor_time_constant_s, dt)
    pushes = bell_profile(problem.patient_pushes, robot.joint_names, ref.time_s)
    external = bell_profile(problem.disturbances, robot.joint_names, ref.time_s)
    patient = PatientModel(settings.muscle, problem.intention, pushes, dt, rng)
    runner = (controller.make_runner() if isinstance(controller, ScheduledController)
              else ControllerRunner(controller, inhibited_controller))
    estimator = CartTableEstimator(settings.estimator)
    posture = PostureLoop(robot, settings.posture, problem.strategy, problem.support_m, dt,
                          offset_feedforward=default_law)
    inhibitor = Inhibitor(settings.inhibition, problem.support_m, dt)
    feedforward = ReferenceFeedforward(robot)
    noise_q = rng.normal(0.0, settings.angle_noise_rad, (n_steps, n))
    noise_v = rng.normal(0.0, settings.velocity_noise_rad_s, (n_steps, n))
    noise_p = rng.normal(0.0, settings.zmp_noise_m, n_steps)

    model, meas_data = robot.model, robot.model.createData()
    share = (robot.total_mass_kg - robot.fixed_mass_kg) / robot.total_mass_kg
    fixed = robot.fixed_mass_kg * np.asarray(robot.fixed_com_m) / robot.total_mass_kg
    fixed_x, fixed_z = float(fixed[0]), float(fixed[2])
    lo, hi = problem.support_m
    q = np.array(ref.angle_rad[0])
    v = np.array(ref.velocity_rad_s[0])
    motor = pin.computeGeneralizedGravity(model, meas_data, q).copy()
    estimator.reset(float(robot.com(q)[0]))
    posture.reset(float(robot.com(q)[0]))
    runner.reset()
    ref_q, ref_v = ref.angle_rad, ref.velocity_rad_s
    use_posture, use_inhibitor = settings.posture_control, settings.inhibitor
    stop_on_loss = settings.stop_on_loss
    idle = patient.idle

    start = time.perf_counter()  # the per-run preparation below is timed with the loop
    # The feedforward (``ReferenceFeedforward``: RNEA at the commanded posture + the
    # reference's damping torque) anticipates the motor lag: the reference one lag ahead.
    lead = int(round(problem.motor_time_constant_s / dt))
    ahead = np.minimum(np.arange(n_steps) + lead, n_steps - 1)
    # Everything a sample reads that is known in advance, one row per sample, read as one
    # list of floats: the n-joint arithmetic of a sample runs on Python floats (a NumPy
    # operation on three elements costs ~0.3 us, the same float arithmetic ~30 ns, reading a
    # row as a list ~0.2 us). The row: [x_r, x'_r, p_r, ZMP noise | theta_ref | theta'_ref |
    # theta_ref - n_theta, theta'_ref - n_theta' (what the joint sensors make of the
    # reference error: theta_ref - (theta + n_theta) = (theta_ref - n_theta) - theta) |
    # theta_ref, theta'_ref, theta''_ref one lag ahead | y_o of a patient who never acts
    # (C_o = 0: his EMG is the noise, known in advance)].
    emg_known = patient.emg_log if idle else np.zeros((n_steps, n))
    rows = np.hstack([ref.com_x_m[:, :1], ref.com_vel_x_m_s[:, :1], ref.zmp_ref_x_m[:, :1],
                      noise_p[:, None], ref_q, ref_v, ref_q - noise_q, ref_v - noise_v,
                      ref_q[ahead], ref_v[ahead], ref.acceleration_rad_s2[ahead], emg_known])
    i_q, i_v, i_meas, i_ff, i_emg = 4, 4 + n, 4 + 2 * n, 4 + 4 * n, 4 + 7 * n
    inputs = runner.inputs  # [y_o, angle errors, velocity errors], read by runner.step()
    outputs = runner.outputs  # [u_m, theta_o], overwritten in place by every runner.step()
    # [theta_ref, theta'_ref, theta''_ref (ahead), delta, u_m, theta_o] -> the saturated
    # motor command, overwritten in place by every feedforward_command()
    # (memoryview: NumPy's stubs declare ndarray a Buffer only for Python >= 3.12)
    feedforward_inputs = memoryview(feedforward.inputs)  # type: ignore[arg-type]
    command = feedforward.output
    # Floats are written into the NumPy buffers the controller and the feedforward read
    # through the buffer protocol (``struct.pack_into``: ~0.2 us, assigning a list ~0.4 us).
    write_inputs = struct.Struct(f"{inputs.size}d").pack_into
    inputs_buffer = memoryview(inputs)  # type: ignore[arg-type]
    write_feedforward = struct.Struct(f"{feedforward.inputs.size}d").pack_into
    # Logs: references to each sample's (new) arrays, delta and theta_o appended flat, all
    # stacked after the loop; scalars into lists (a list store is ~30 ns).
    angle_log: list[np.ndarray | None] = [None] * n_steps
    velocity_log: list[np.ndarray | None] = [None] * n_steps
    motor_log: list[np.ndarray | None] = [None] * n_steps
    delta_log: list[float] = []
    offset_log: list[float] = []
    log_delta, log_offset = delta_log.extend, offset_log.extend
    zmp_log, est_log = [0.0] * n_steps, [0.0] * n_steps
    fx_log, fz_log = [0.0] * n_steps, [0.0] * n_steps
    cx_log, cz_log = [0.0] * n_steps, [0.0] * n_steps
    inh_log = [False] * n_steps
    zeros = [0.0] * n
    delta, delta_rate = zeros, zeros
    other, total, theta_m = np.zeros(n), np.zeros(n), np.zeros(n)
    offset = outputs[n:].tolist()
    lost_at, direction = None, None
    gain = 1.0
    acceleration, ground_reaction, plant_step = (plant.acceleration, plant.ground_reaction,
                                                 plant.step)
    patient_step, estimate, posture_advance = patient.step, estimator.update, posture.advance
    inhibit, runner_step, set_inhibition = inhibitor.update, runner.step, runner.set_inhibition
    schedule = runner.schedule if isinstance(runner, ScheduledRunner) else None
    feedforward_command, add, center_of_mass = feedforward.evaluate, np.add, pin.centerOfMass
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
        angle_log[k] = q
        velocity_log[k] = v
        motor_log[k] = motor
        cx_log[k], cz_log[k], fx_log[k], fz_log[k], zmp_log[k] = cx, cz, fx, fz, zmp
        if (zmp < lo or zmp > hi) and stop_on_loss:
            lost_at, direction = float(ref.time_s[k]), "backward" if zmp < lo else "forward"
            est_log[k] = est_log[k - 1] if k else zmp
            log_delta(zeros)
            log_offset(zeros)
            break
        # sensors and the estimator
        add(q, noise_q[k], out=theta_m)
        com_x_m, _, com_z_m = center_of_mass(model, meas_data, theta_m).tolist()
        x_hat, _, _, p_hat = estimate(share * com_x_m + fixed_x, zmp + row[3],
                                      share * com_z_m + fixed_z)
        est_log[k] = p_hat
        if scheduled:  # the posture schedule's weights from the measured angles
            schedule(theta_m)  # type: ignore[misc]
        if use_inhibitor:
            on, level = inhibit(p_hat)
            inh_log[k] = on
            if has_variant:
                if level != runner.inhibition:
                    set_inhibition(level)
            else:
                gain = 1.0 - level
        if use_posture:
            delta, delta_rate = posture_advance(row[0], row[1], row[2], x_hat, p_hat,
                                                row[i_q:i_v], row[i_v:i_meas], offset)
        log_delta(delta)
        log_offset(offset)
        # the primary loop: inputs [gain y_o, theta_ref + delta - theta, theta'_ref + delta'
        # - theta'] (the sensor noise is in the reference part of the row)
        if gain != 1.0:
            emg = [gain * e for e in emg]
        errors = map(fsub, map(fadd, row[i_meas:i_ff], delta + delta_rate),
                     q.tolist() + v.tolist())
        write_inputs(inputs_buffer, 0, *emg, *errors)
        runner_step()  # updates the outputs y = [u_m, theta_o] in place
        y = outputs.tolist()
        offset = y[n:]  # what the next postural step sees
        # u = sat(u_m + tau_ff + D theta'_ref), the feedforward at the commanded posture
        # theta_ref + delta + theta_o with the controller's new theta_o, into ``command``
        write_feedforward(feedforward_inputs, 0, *row[i_ff:i_emg], *delta, *y)
        feedforward_command()
        q, v, motor = plant_step(q, v, motor, command, other, a)
    m = k + 1
    angle_arr, velocity_arr, motor_arr = (np.array(log[:m]) for log in (angle_log, velocity_log,
                                                                          motor_log))
    delta_arr = np.array(delta_log).reshape(m, n)
    offset_arr = np.array(offset_log).reshape(m, n)
    wall = time.perf_counter() - start
    simulated = float(ref.time_s[k]) + (dt if lost_at is None else 0.0)
    return SimulationResult(
        exercise=problem.exercise, scenario=problem.scenario, references=ref.kind,
        joint_names=robot.joint_names, support_m=problem.support_m,
        posture_control=use_posture, inhibitor=use_inhibitor, strategy=problem.strategy,
        time_s=ref.time_s[:m], angle_rad=angle_arr, velocity_rad_s=velocity_arr,
        motor_torque_nm=motor_arr, patient_torque_nm=patient.torque_log[:m],
        emg_nm=patient.emg_log[:m], external_torque_nm=external[:m],
        reference_angle_rad=ref_q[:m], delta_rad=delta_arr, offset_rad=offset_arr,
        com_m=np.column_stack([cx_log[:m], cz_log[:m]]), zmp_x_m=np.array(zmp_log[:m])[:, None],
        zmp_est_x_m=np.array(est_log[:m])[:, None], zmp_ref_x_m=ref.zmp_ref_x_m[:m],
        com_ref_x_m=ref.com_x_m[:m], ground_force_n=np.column_stack([fx_log[:m], fz_log[:m]]),
        inhibitor_on=np.array(inh_log[:m], dtype=bool),
        lost_at_s=lost_at, lost_direction=direction,
        real_time_factor=simulated / wall if wall > 0 else float("inf"), seed=settings.seed,
    )
