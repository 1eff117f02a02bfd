"""A ``Fault`` (``exotraj.simulation.faults``) injected into the parts of one sagittal run
(``inject_fault``), before the loop reads them; the loop itself is unchanged:

- ``emg_dropout`` / ``emg_spike``: the measured EMG y_o (``PatientModel.emg_log``, which the
  loop reads, and records) zeroed over [onset, onset + size), or given five 2 ms spikes of
  +-size [N m] in the 0.5 s after the onset (signs from the seed: a motion artefact is a step
  of the electrode's potential, far faster than a muscle's 50 ms activation);
- ``sensor_noise``: the encoder and ZMP noise of every sample from the onset times size;
- ``force_bias``: an offset of size [N] on the footplate's toe-edge force sensor (lever
  ``support_m[1]`` from the ankle) shifts the measured ZMP by size x lever / weight (the
  first-order effect of the offset on the centre of pressure sum F_i x_i / sum F_i);
- ``inertia_mismatch``, ``motor_weak``, ``latency``: the plant (``FaultyPlant``): its
  segments' masses and rotational inertias times (1 + size) while the controller keeps its
  model; the command it receives clipped at size x the motor limit; the command it receives
  the one computed ``round(size / dt)`` samples earlier.
"""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np
import pinocchio as pin

from exotraj.model import GRAVITY_M_S2, Robot, Seat
from exotraj.simulation.faults import Fault, onset_of
from exotraj.simulation.sagittal.loop_parts import LoopParts
from exotraj.simulation.sagittal.patient_model import PatientModel
from exotraj.simulation.sagittal.plant import MultibodyPlant
from exotraj.simulation.sagittal.problem import SimulationProblem, SimulationSettings

__all__ = ["FaultyPlant", "inject_fault", "scaled_robot"]

#: emg_spike: how many spikes, how long each [s], over how long after the onset [s].
SPIKES, SPIKE_S, SPIKE_WINDOW_S = 5, 0.002, 0.5


def scaled_robot(robot: Robot, ratio: float) -> Robot:
    """``robot`` with every moving segment's mass and rotational inertia times ``ratio``
    (its centre of mass where it was): the plant of ``inertia_mismatch``."""
    model = pin.Model(robot.model)
    for i in range(1, model.njoints):
        inertia = model.inertias[i]
        model.inertias[i] = pin.Inertia(inertia.mass * ratio, inertia.lever,
                                        inertia.inertia * ratio)
    moving = robot.total_mass_kg - robot.fixed_mass_kg
    return dataclasses.replace(robot, model=model,
                               total_mass_kg=robot.fixed_mass_kg + ratio * moving)


class FaultyPlant(MultibodyPlant):
    """The plant with a weakened motor or a late command (module docstring).
    ``limit_nm``: the torque each motor can deliver [N m] (None: the command as given);
    ``delay_samples`` from sample ``onset``; ``sent``, ``applied``: the command the controller
    sent and the one the motors applied, each sample [N m]."""

    def __init__(self, robot: Robot, motor_time_constant_s: float, dt_s: float,
                 seat: Seat | None, q0: np.ndarray, limit_nm: np.ndarray | None = None,
                 delay_samples: int = 0, onset: int = 0) -> None:
        super().__init__(robot, motor_time_constant_s, dt_s, seat, q0)
        self.limit_nm = limit_nm
        self.delay_samples, self.onset = delay_samples, onset
        self.sent: list[np.ndarray] = []
        self.applied: list[np.ndarray] = []
        self._queue: deque[np.ndarray] = deque(maxlen=delay_samples + 1)

    def step(self, q: np.ndarray, v: np.ndarray, motor: np.ndarray, command: np.ndarray,
             other: np.ndarray, a1: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        u = np.array(command, dtype=float)  # the loop's buffer: copied, it is overwritten
        self.sent.append(u)
        self._queue.append(u)
        if self.delay_samples and len(self.applied) >= self.onset:
            u = self._queue[0]  # maxlen delay + 1: the oldest is delay samples old
        if self.limit_nm is not None:
            u = np.clip(u, -self.limit_nm, self.limit_nm)
        self.applied.append(u)
        return super().step(q, v, motor, u, other, a1)


def _emg(patient: PatientModel, fault: Fault, start: int, dt: float, seed: int,
         joint: int | None) -> None:
    """The EMG faults (module docstring), written into what the loop reads."""
    n_steps, n = patient.emg_log.shape
    joints = slice(None) if joint is None else joint
    mask, spikes = np.ones((n_steps, n)), np.zeros((n_steps, n))
    if fault.name == "emg_dropout":
        mask[start:start + int(round(fault.magnitude / dt)), joints] = 0.0
    else:
        rng = np.random.default_rng([seed, 7919])
        width = max(1, int(round(SPIKE_S / dt)))
        for at in rng.integers(start, start + int(SPIKE_WINDOW_S / dt), SPIKES):
            rows = slice(int(at), min(int(at) + width, n_steps))
            spikes[rows, joints] += rng.choice((-1.0, 1.0)) * fault.magnitude
    if patient.idle:  # the loop reads the known EMG from the log
        patient.emg_log *= mask
        patient.emg_log += spikes
        return
    inner = patient.step

    def step(k: int, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        torque, emg = inner(k, velocity)
        emg *= mask[k]  # a view of the log's row: the log records what was measured
        emg += spikes[k]
        return torque, emg

    patient.step = step  # type: ignore[method-assign]


def _joint_index(robot: Robot, fault: Fault) -> int | None:
    if fault.joint is None:
        return None
    if fault.joint not in robot.joint_names:
        from exotraj.errors import SimulationInputError

        raise SimulationInputError(f"fault {fault.name}: joint {fault.joint!r}, expected one "
                                   f"of {robot.joint_names}")
    return robot.joint_names.index(fault.joint)


def inject_fault(problem: SimulationProblem, settings: SimulationSettings,
                 parts: LoopParts) -> LoopParts:
    """``parts`` with ``settings.fault`` in them (module docstring); as they were without."""
    fault = settings.fault
    if fault is None:
        return parts
    robot, ref = problem.robot, problem.reference
    dt = ref.dt_s
    start = min(int(round(onset_of(fault, float(ref.time_s[-1]), settings.seed) / dt)),
                ref.n_samples - 1)
    joint = _joint_index(robot, fault)
    if fault.name in ("emg_dropout", "emg_spike"):
        _emg(parts.patient, fault, start, dt, settings.seed, joint)
    elif fault.name == "sensor_noise":
        for noise in (parts.noise_q, parts.noise_v, parts.noise_p):
            noise[start:] *= fault.magnitude
    elif fault.name == "force_bias":
        parts.noise_p[start:] += (fault.magnitude * problem.support_m[1]
                                  / (robot.total_mass_kg * GRAVITY_M_S2))
    else:
        plant_robot, limit, delay = robot, None, 0
        if fault.name == "inertia_mismatch":
            plant_robot = scaled_robot(robot, 1.0 + fault.magnitude)
        elif fault.name == "motor_weak":
            limit = np.array(robot.max_torque_nm, dtype=float)
            limit[slice(None) if joint is None else joint] *= fault.magnitude
        else:
            delay = int(round(fault.magnitude / dt))
        plant = FaultyPlant(plant_robot, problem.motor_time_constant_s, dt, problem.seat,
                            np.array(ref.angle_rad[0]), limit, delay, start)
        parts = dataclasses.replace(parts, plant=plant)
    return parts
