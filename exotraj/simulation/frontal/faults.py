"""A ``Fault`` (``exotraj.simulation.faults``) in the frontal closed loop (``inject_fault``),
put around the loop's parts before it runs (the law inside a ``FaultyFrontalLaw``, new inputs,
new plant dynamics: nothing is patched); the loop itself is unchanged:

- ``emg_dropout`` / ``emg_spike``: the patient's EMG-derived intentions (stance-ankle torque
  [N m], free-foot force [N], ``FrontalInputs``) read zero over [onset, onset + size), or get
  five 2 ms spikes of +-size (N m on the ankle; the same number in N on the foot) in the 0.5 s
  after the onset (``exotraj.simulation.sagittal.faults``);
- ``sensor_noise``: the controller reads the joint angles and speeds with encoder noise of
  ``size`` times the sagittal loop's nominal (1e-4 rad, 2e-3 rad/s; the frontal loop's
  encoders are otherwise exact), from the onset;
- ``motor_weak``: the plant's motors saturate at size x the limit: the loop runs on new
  dynamics built with that limit (``plant_dynamics``), the controller's are unchanged;
- ``inertia_mismatch``: the plant's every moving segment (1 + size) x heavier, mass and
  rotational inertia (``exotraj.simulation.sagittal.faults.scaled_robot``): the loop runs on
  new dynamics of that robot, the controller keeps its model (``plant_dynamics``);
- ``latency``: the command the plant receives is the one computed ``round(size / 1 ms)``
  control cycles earlier, from the onset.

``force_bias`` is not modelled in the frontal loop (exotraj's frontal law reads no footplate
force sensor): ``FRONTAL_FAULTS`` lists those that are.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Callable

import numpy as np

from exotraj.errors import SimulationInputError
from exotraj.model.frontal.dynamics import STEP_S, FrontalDynamics
from exotraj.simulation.faults import Fault, onset_of
from exotraj.simulation.frontal.simulator import FrontalInputs
from exotraj.simulation.sagittal.faults import scaled_robot

__all__ = ["FRONTAL_FAULTS", "FaultyFrontalLaw", "inject_fault", "plant_dynamics"]

FRONTAL_FAULTS = ("emg_dropout", "emg_spike", "sensor_noise", "inertia_mismatch",
                  "motor_weak", "latency")
#: The sagittal loop's nominal encoder noise [rad], [rad/s] (``SimulationSettings``).
ENCODER_NOISE = (1e-4, 2e-3)
#: emg_spike: how many spikes, how long each [s], over how long after the onset [s].
SPIKES, SPIKE_S, SPIKE_WINDOW_S = 5, 0.002, 0.5


def _spikes(fault: Fault, onset_s: float, seed: int) -> Callable[[float], float]:
    rng = np.random.default_rng([seed, 7919])
    starts = rng.uniform(onset_s, onset_s + SPIKE_WINDOW_S, SPIKES)
    signs = rng.choice((-1.0, 1.0), SPIKES)

    def spike(t: float) -> float:
        inside = (t >= starts) & (t < starts + SPIKE_S)
        return float(np.sum(np.where(inside, signs * fault.magnitude, 0.0)))

    return spike


def _emg(inputs: FrontalInputs, fault: Fault, onset_s: float, seed: int) -> FrontalInputs:
    ankle, foot = inputs.patient_ankle_nm, inputs.patient_foot_force_n
    if fault.name == "emg_dropout":
        end = onset_s + fault.magnitude

        def dropped_ankle(t: float) -> float:
            return 0.0 if onset_s <= t < end else ankle(t)

        def dropped_foot(t: float) -> np.ndarray:
            return np.zeros(2) if onset_s <= t < end else foot(t)

        return dataclasses.replace(inputs, patient_ankle_nm=dropped_ankle,
                                   patient_foot_force_n=dropped_foot)
    spike = _spikes(fault, onset_s, seed)
    return dataclasses.replace(inputs, patient_ankle_nm=lambda t: ankle(t) + spike(t),
                               patient_foot_force_n=lambda t: foot(t) + spike(t))


class FaultyFrontalLaw:
    """The run's frontal law read through a sensor fault or a late cycle (module docstring):
    ``command`` is the wrapped law's, with the encoder noise (``sensor_noise``) on what it
    reads or the command of ``round(size / STEP_S)`` cycles before (``latency``) handed on,
    from ``onset_s`` [s]; everything else the loop asks or sets (references, stance, the
    inhibitor's override) is the wrapped law's own. ``seed``: the noise's stream."""

    def __init__(self, law, fault: Fault, onset_s: float, seed: int) -> None:  # type: ignore[no-untyped-def]
        if fault.name not in ("sensor_noise", "latency"):
            raise SimulationInputError(f"fault {fault.name}: not a fault of the law's command")
        own = self.__dict__
        own["law"], own["fault"], own["onset_s"] = law, fault, onset_s
        own["_rng"] = np.random.default_rng([seed, 104729])
        own["_std"] = tuple(fault.magnitude * s for s in ENCODER_NOISE)
        delay = int(round(fault.magnitude / STEP_S))
        own["_sent"] = deque(maxlen=delay + 1)

    def __getattr__(self, name: str):  # type: ignore[no-untyped-def]
        return getattr(self.__dict__["law"], name)

    def __setattr__(self, name: str, value: object) -> None:
        setattr(self.law, name, value)  # the loop sets the law's own state (ankle_override)

    def command(self, t: float, q: np.ndarray, v: np.ndarray, double: bool) -> np.ndarray:
        inner = self.law.command
        if self.fault.name == "sensor_noise":
            if t < self.onset_s:
                return inner(t, q, v, double)
            angle_std, speed_std = self._std
            q = q + self._rng.normal(0.0, angle_std, q.shape)
            self.__dict__["measured_q"] = q  # what the encoders read (the supervisor's too)
            return inner(t, q, v + self._rng.normal(0.0, speed_std, v.shape), double)
        self._sent.append(np.array(inner(t, q, v, double), dtype=float))
        return self._sent[0] if t >= self.onset_s else self._sent[-1]


def inject_fault(fault: Fault | None, controller,  # type: ignore[no-untyped-def]
                 inputs: FrontalInputs, seed: int | None):
    """(law, inputs) of the run with ``fault`` (module docstring): the controller, or a
    ``FaultyFrontalLaw`` around it, and the inputs; None: both as they were. The plant's
    saturation (``motor_weak``): `plant_dynamics`."""
    if fault is None:
        return controller, inputs
    if fault.name not in FRONTAL_FAULTS:
        raise SimulationInputError(f"fault {fault.name}: not modelled in the frontal loop; "
                                   f"its faults: {', '.join(FRONTAL_FAULTS)}")
    if fault.joint is not None:
        raise SimulationInputError(f"fault {fault.name}: the frontal loop's faults hit every "
                                   "joint (no joint=)")
    seed = 0 if seed is None else seed
    onset = onset_of(fault, float(controller.ref.duration_s), seed)
    if fault.name in ("emg_dropout", "emg_spike"):
        return controller, _emg(inputs, fault, onset, seed)
    if fault.name in ("motor_weak", "inertia_mismatch"):
        return controller, inputs  # the plant's, not the inputs': plant_dynamics
    return FaultyFrontalLaw(controller, fault, onset, seed), inputs


def plant_dynamics(fault: Fault | None, dyn: FrontalDynamics) -> FrontalDynamics:
    """The dynamics the loop's plant runs on: with ``motor_weak``, new dynamics whose motors
    saturate at size x ``dyn``'s limits; with ``inertia_mismatch``, new dynamics of the robot
    with every moving segment (1 + size) x heavier (``dyn``, the controller's, unchanged in
    both); else ``dyn``."""
    if fault is None or fault.name not in ("motor_weak", "inertia_mismatch"):
        return dyn
    if fault.name == "motor_weak":
        return dyn.with_torque_limit(fault.magnitude * np.asarray(dyn.tau_max, dtype=float))
    other = FrontalDynamics(scaled_robot(dyn.robot, 1.0 + fault.magnitude),
                            dyn.motor_time_constant_s, dyn.binding,
                            np.asarray(dyn.tau_max, dtype=float))
    other.set_anchor(dyn.anchor_m)
    return other
