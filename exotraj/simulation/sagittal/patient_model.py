"""The patient: scripted intentions -> muscle activation -> joint torques C_o, and their EMG
measure y_o = C_o + n_o (the "patient dynamics" block of [0049] and the EMG sensors 14).

Per joint, the intention gives a desired torque tau_d(t, theta, theta') [N m]; the neural
excitation u = clip(tau_d / strength, -1, 1) drives the activation a through first-order
activation dynamics, T_a a' = u - a (T_a ~ 50 ms, the muscle response time constant), and
C_o = strength x a. The activation is integrated exactly over each 1 ms sample (the
excitation held), which is the discrete patient model the simulator samples.

Intentions ("follow", "resist", "relax", plus bell-shaped pushes on top of any of them):

- follow: the patient goes along with the exoskeleton and adds no torque (tau_d = 0);
- resist: the patient opposes the motion, tau_d = -b_resist theta' (a viscous resistance);
- relax: the limp patient, whose passive tissues damp the joints, tau_d = -b_passive theta';
- pushes: ``BellTorque`` profiles, e.g. the erroneous forward ankle push of [0126] (a positive
  ankle torque turns the shank forward).

EMG measure ([0046]): y_o = C_o (1 + n_rel) + n_abs, white Gaussian per sample with relative
std ``emg_relative_noise`` (processed surface EMG estimates torque to ~10-20 %) and absolute
std ``emg_noise_nm`` (the floor of a processed resting EMG, 0.3 N m: the admittance turns
EMG noise into real joint motion, and 1 N m already moves the ZMP by ~7 mm rms), from a
seeded generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from exotraj.errors import ExotrajError

__all__ = [
    "INTENTIONS",
    "BellTorque",
    "MuscleSettings",
    "PatientModel",
    "bell_profile",
]

INTENTIONS = ("follow", "resist", "relax")


class PatientModelError(ExotrajError, ValueError):
    """A patient-model parameter is invalid."""


@dataclass(frozen=True, slots=True)
class BellTorque:
    """A bell-shaped (raised-cosine) torque on joint ``joint`` [URDF name]: 0 before
    ``start_s``, peak ``amplitude_nm`` [N m] at start + duration/2, 0 after start + duration."""

    joint: str
    amplitude_nm: float
    start_s: float
    duration_s: float = 0.6

    def __post_init__(self) -> None:
        if not (math.isfinite(self.amplitude_nm) and math.isfinite(self.start_s)
                and self.start_s >= 0):
            raise PatientModelError(f"BellTorque: amplitude {self.amplitude_nm!r} N m and start "
                                    f"{self.start_s!r} s must be finite, start >= 0")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise PatientModelError(f"BellTorque.duration_s = {self.duration_s!r}: expected > 0")


def bell_profile(bells: tuple[BellTorque, ...], joint_names: tuple[str, ...],
                 time_s: np.ndarray) -> np.ndarray:
    """The sum of ``bells`` sampled at ``time_s``: (n_samples, n_joints) [N m]."""
    out = np.zeros((len(time_s), len(joint_names)))
    for bell in bells:
        if bell.joint not in joint_names:
            raise PatientModelError(f"BellTorque.joint = {bell.joint!r}: expected one of "
                                    f"{joint_names}")
        phase = (time_s - bell.start_s) / bell.duration_s
        inside = (phase >= 0) & (phase <= 1)
        out[:, joint_names.index(bell.joint)] += np.where(
            inside, bell.amplitude_nm * 0.5 * (1 - np.cos(2 * np.pi * phase)), 0.0)
    return out


@dataclass(frozen=True, slots=True)
class MuscleSettings:
    """activation_time_constant_s: T_a [s]; strength_nm: the largest torque per joint [N m]
    (both legs, sagittal: ankle, knee, hip); resist_viscosity_nms_rad, passive_viscosity_nms_rad
    [N m s/rad]; emg_relative_noise [-], emg_noise_nm [N m] (module docstring)."""

    activation_time_constant_s: float = 0.05
    strength_nm: tuple[float, ...] = (200.0, 250.0, 250.0)
    resist_viscosity_nms_rad: float = 30.0
    passive_viscosity_nms_rad: float = 2.0
    emg_relative_noise: float = 0.1
    emg_noise_nm: float = 0.3

    def __post_init__(self) -> None:
        values = (self.activation_time_constant_s, *self.strength_nm)
        if not all(math.isfinite(v) and v > 0 for v in values):
            raise PatientModelError("MuscleSettings: the activation time constant and the "
                                    "strengths must be > 0")
        for name in ("resist_viscosity_nms_rad", "passive_viscosity_nms_rad",
                     "emg_relative_noise", "emg_noise_nm"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise PatientModelError(f"MuscleSettings.{name} = {value!r}: expected >= 0")


class PatientModel:
    """The patient over one run of ``n_steps`` samples of ``dt_s`` [s] (module docstring).

    ``step(k, velocity)`` advances to sample k and returns (C_o, y_o) [N m] as views, which
    are also the rows k of ``torque_log`` and ``emg_log`` (n_steps, n_joints): the patient
    records its own history, so the loop does not copy it. A patient that only follows and
    is never scripted to push has C_o = 0 and y_o = the EMG noise floor, known in advance.
    """

    def __init__(self, settings: MuscleSettings, intention: str, pushes_nm: np.ndarray,
                 dt_s: float, rng: np.random.Generator) -> None:
        if intention not in INTENTIONS:
            raise PatientModelError(f"intention = {intention!r}: expected one of {INTENTIONS}")
        n_steps, n = pushes_nm.shape
        if len(settings.strength_nm) < n:
            raise PatientModelError(f"MuscleSettings.strength_nm has "
                                    f"{len(settings.strength_nm)} joints, the model {n}")
        self._strength = np.array(settings.strength_nm[:n], dtype=float)
        self._pushes = np.array(pushes_nm, dtype=float)
        self._alpha = 1.0 - math.exp(-dt_s / settings.activation_time_constant_s)
        self._viscosity = {"follow": 0.0, "resist": settings.resist_viscosity_nms_rad,
                           "relax": settings.passive_viscosity_nms_rad}[intention]
        self._relative = rng.normal(0.0, settings.emg_relative_noise, (n_steps, n))
        self._absolute = rng.normal(0.0, settings.emg_noise_nm, (n_steps, n))
        self._idle = self._viscosity == 0.0 and not np.any(self._pushes)
        self.activation = np.zeros(n)
        self._excitation = np.zeros(n)
        self._zero = np.zeros(n)
        self._zero.setflags(write=False)
        self.torque_log = np.zeros((n_steps, n))
        self.emg_log = self._absolute.copy() if self._idle else np.zeros((n_steps, n))

    @property
    def idle(self) -> bool:
        """True when C_o = 0 throughout (follows, never pushes): ``step`` then only reads
        ``emg_log``."""
        return self._idle

    def step(self, k: int, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._idle:
            return self._zero, self.emg_log[k]
        u = self._excitation
        np.multiply(velocity, -self._viscosity, out=u)
        u += self._pushes[k]
        u /= self._strength
        np.minimum(np.maximum(u, -1.0, out=u), 1.0, out=u)
        u -= self.activation
        u *= self._alpha
        self.activation += u
        torque, emg = self.torque_log[k], self.emg_log[k]
        np.multiply(self.activation, self._strength, out=torque)
        np.multiply(self._relative[k], torque, out=emg)
        emg += torque
        emg += self._absolute[k]
        return torque, emg
