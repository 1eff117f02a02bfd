"""The supervisor in the sagittal loop (``exotraj.control.supervisor``): the self-test before
the start (``self_test_run``) and the per-cycle watch and safe stop (``supervised``).

The safe stop: from the cycle after the violation the references that the loop tracks
(``known_rows``: the joint references, their lagged copy for the feedforward, the COG and ZMP
references of the postural loop) are replaced by a stop reference from the reference state
(theta_s, theta'_s) at the violation, critically damped,

    theta'(t) = theta'_s (1 + t / T) exp(-t / T),
    theta(t) = theta_s + theta'_s (2 T - (2 T + t) exp(-t / T)),
    theta''(t) = -theta'_s t / T^2 exp(-t / T),

(T = ``stop_time_constant_s``, 0.2 s: a speed of 1.5 rad/s is under 0.1 rad/s after 4.3 T =
0.87 s). The deceleration starts from zero and peaks at theta'_s / (e T) (t = T): stopping
the body's lean moves the ZMP towards the capture point, x''/omega^2 = (x - p), and a step in
the deceleration (an exponential stop, T = 0.1 s) moved it 70 mm at once and tipped the
footplate in the patent's chair-posture run. Then held, the COG and ZMP references those of
the held posture (statically balanced over the footplate), and the EMG the primary law reads
zeroed, the known and the live patient's alike (the held device no longer follows the
patient: in the patent's ankle push without the postural loop, an admittance still fed the
push carried the ZMP over the heel 12-30 ms after the stop, whenever it came). The primary
law, the postural loop and the inhibitor keep running on it, the torque saturated at the
motors' limits as always. Seated, the seat keeps the share of the weight it carried at the
stop (the motors' planned seat-force share frozen there: followed on, it lifted the held
patient off the seat at the planned seat-off and tipped him backward). The seat's
controlled descent is not modelled: on a chair the stop holds the posture too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.control.supervisor import Supervisor, SupervisorSettings, self_test
from exotraj.simulation.sagittal.control_step import ControlStep
from exotraj.simulation.sagittal.faults import FaultyPlant
from exotraj.simulation.sagittal.loop_parts import LoopParts, row_columns
from exotraj.simulation.sagittal.problem import SimulationProblem

__all__ = ["StopRecord", "self_test_run", "stop_profile", "supervised"]

@dataclass(slots=True)
class StopRecord:
    """What the supervisor did in a run: ``stopped_at_s`` and ``reason`` of the safe stop
    (None, "": it never fired); ``settled_at_s``: when every measured joint speed was first
    under the stop speed after it [s] (None: never)."""

    stopped_at_s: float | None = None
    reason: str = ""
    settled_at_s: float | None = None


def _available_nm(problem: SimulationProblem, parts: LoopParts) -> np.ndarray:
    plant = parts.plant
    if isinstance(plant, FaultyPlant) and plant.limit_nm is not None:
        return np.asarray(plant.limit_nm)  # what the motors' self-test measures
    return np.asarray(problem.robot.max_torque_nm, dtype=float)


def self_test_run(problem: SimulationProblem, parts: LoopParts) -> None:
    """Before the start: refuse (``SelfTestRefused``) when a motor cannot deliver the
    plan's static torque g(theta_ref) (less the seat's share), every 10 ms of the plan, or
    when the weight at rest (the plant's: what the footplate and seat sensors sum to)
    differs from the model's."""
    robot, ref = problem.robot, problem.reference
    every = max(1, int(round(0.01 / ref.dt_s)))
    data = robot.model.createData()
    need = np.array([pin.computeGeneralizedGravity(robot.model, data, ref.angle_rad[k])
                     for k in range(0, ref.n_samples, every)])
    if parts.seat_torque is not None:
        need = need + parts.seat_torque[::every]
    self_test(need, _available_nm(problem, parts), robot.joint_names, robot.total_mass_kg,
              parts.plant.robot.total_mass_kg)


def _stop_rows(problem: SimulationProblem, parts: LoopParts, rows: np.ndarray, k: int,
               time_constant_s: float) -> None:
    """Rows k+1.. the stop reference (module docstring), written in place."""
    ref, robot, n = problem.reference, problem.robot, problem.robot.nq
    i_q, i_v, i_meas, i_ff, i_emg = row_columns(n)
    dt, lead = ref.dt_s, int(round(problem.motor_time_constant_s / ref.dt_s))
    q_s, v_s = np.asarray(ref.angle_rad[k]), np.asarray(ref.velocity_rad_s[k])
    t = (np.arange(1, ref.n_samples - k) * dt)[:, None]
    q, v, _ = stop_profile(q_s, v_s, t, time_constant_s)
    q_ahead, v_ahead, a_ahead = stop_profile(q_s, v_s, t + lead * dt, time_constant_s)
    com_x = float(robot.com(q[-1])[0])
    future = slice(k + 1, ref.n_samples)
    rows[future, 0:3] = (com_x, 0.0, com_x)
    rows[future, i_q:i_v] = q
    rows[future, i_v:i_meas] = v
    rows[future, i_meas:i_meas + n] = q - parts.noise_q[future]
    rows[future, i_meas + n:i_ff] = v - parts.noise_v[future]
    rows[future, i_ff:i_ff + n] = q_ahead
    rows[future, i_ff + n:i_ff + 2 * n] = v_ahead
    rows[future, i_ff + 2 * n:i_emg] = a_ahead
    rows[future, i_emg:] = 0.0
    if parts.seat_torque is not None:  # the seat keeps the share it carries at the stop
        parts.seat_torque[future] = parts.seat_torque[k]


def stop_profile(q_s: np.ndarray, v_s: np.ndarray, t: np.ndarray, time_constant_s: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The critically damped stop (module docstring) at the times ``t`` (m, 1) [s]: angles,
    speeds and accelerations (m, n) [rad, rad/s, rad/s^2]."""
    tau = time_constant_s
    decay = np.exp(-t / tau)
    return (q_s + v_s * (2.0 * tau - (2.0 * tau + t) * decay), v_s * (1.0 + t / tau) * decay,
            -v_s * t / tau**2 * decay)


def supervised(problem: SimulationProblem, parts: LoopParts, rows: np.ndarray,
               control: ControlStep, settings: SupervisorSettings | None = None
               ) -> tuple[ControlStep, StopRecord]:
    """``control`` followed, each sample, by the supervisor's watch (module docstring), as
    one ``ControlStep`` (the loop calls it in place of ``control``: without the supervisor
    the loop calls ``control`` itself, no per-sample watch), and the record it fills."""
    settings = settings or SupervisorSettings()
    robot, ref = problem.robot, problem.reference
    supervisor = Supervisor(settings, robot.lower_rad, robot.upper_rad,
                            np.asarray(robot.max_torque_nm), problem.support_m, ref.dt_s)
    record, command, time_s = StopRecord(), parts.feedforward.output, ref.time_s
    watch_cycle, slow = supervisor.watch, settings.stop_speed_rad_s
    plant, noise_v = parts.plant, parts.noise_v
    # the whole body's COG from the moving bodies' (as the loop's estimator reads it)
    share = (robot.total_mass_kg - robot.fixed_mass_kg) / robot.total_mass_kg
    fixed_x, _, fixed_z = (robot.fixed_mass_kg * np.asarray(robot.fixed_com_m)
                           / robot.total_mass_kg).tolist()

    zeros = [0.0] * robot.nq

    def watched(k, row, emg, q, v, theta_m, zmp_m, seated):
        if record.stopped_at_s is not None:
            emg = zeros  # the held device no longer follows the patient
        out = control(k, row, emg, q, v, theta_m, zmp_m, seated)
        if record.stopped_at_s is None:
            reason = watch_cycle(theta_m.tolist(), command.tolist(), emg,
                                 (out[0], out[1], share * out[7] + fixed_z),
                                 zmp_m, share * out[6] + fixed_x, not plant.seated, row[2])
            if reason is not None:
                record.stopped_at_s, record.reason = float(time_s[k]), reason
                _stop_rows(problem, parts, rows, k, settings.stop_time_constant_s)
        elif record.settled_at_s is None and max(map(abs, (v + noise_v[k]).tolist())) < slow:
            record.settled_at_s = float(time_s[k])
        return out

    return watched, record


def stop_met(record: StopRecord, stop_time_s: float) -> bool:
    """Whether the safe stop reached its speed within ``stop_time_s`` [s] (math.inf: any)."""
    if record.stopped_at_s is None or record.settled_at_s is None:
        return False
    return record.settled_at_s - record.stopped_at_s <= stop_time_s or math.isinf(stop_time_s)
