"""The run-time safety supervisor (the "safety manager" of clinical exoskeleton stacks): it
watches every control cycle and, on the first violation, asks for a safe stop.

Before the start, ``self_test`` compares what each motor can deliver (the motors' self-test)
with the largest torque the plan needs, and the weight the footplate and seat sensors
measure at rest with the model's: a motor that cannot carry the plan, or a patient more than
``weight_tolerance`` heavier or lighter than the model the controller was made for, refuses
the run (``SelfTestRefused``: the outcome ``refused``; enter the patient's real mass).

Each cycle, ``Supervisor.watch`` reads only what the device measures (never the simulator's
truth) and returns the reason of the first violation (None while all is well):

- ``joint_limits``: a measured angle beyond its range by more than ``joint_tolerance_rad``;
- ``torque_saturation``: a motor commanded at its limit for ``saturation_s`` running;
- ``zmp_margin``: on the feet (for ``feet_settle_s`` running: after a seat-off, the filter's
  estimate first converges from the seat's share), the footplate's measured ZMP, low-passed
  over ``zmp_filter_s``, within ``zmp_margin_m`` of a footplate edge (0: outside it; the last
  resort: the Kalman filter's p^ = x^ - z x''^ / g is no witness here, it left the footplate
  by 0.7 mm in the nominal planned sit-stand cycle, whose true ZMP kept 4.6 mm), or the
  capture point x^ + x'^ / omega (omega = sqrt(g / z), the
  linear-inverted-pendulum's: where the ZMP must go to bring the COG to rest) within
  ``capture_margin_m`` of an edge: past it the body cannot stop over the footplate, so the
  supervisor stops the device while it still can (measured, the patent's runs without the
  postural loop: the capture point leaves the footplate 0.05-0.2 s before the ZMP does);
  A ZMP nearer than ``plan_zone_m`` to an edge and more than ``plan_excess_m`` nearer it
  than the plan's ZMP reference p_r (the ZMP the planned motion demands) is a violation too:
  the planner kept its margin on p_r, so a measured ZMP that eats into the last centimetres
  beyond the plan is driven by something the plan does not know (a push, a model error), and
  it can reach the edge in tens of milliseconds while the COG stays put (measured, the
  patent's ankle push without the postural loop: the filtered ZMP 20 mm from the heel edge
  and 35 mm beyond p_r 12 ms before the footplate tips, the capture point 77 mm inside; the
  nominal runs come within 8 mm of the heel but never more than 10 mm beyond p_r);
- ``emg_range`` / ``emg_rate`` / ``emg_flat``: an EMG channel beyond +-``emg_range_nm``,
  changing faster than ``emg_rate_nm_s`` (a motion artefact: the muscles' activation time
  constant keeps a real torque far slower), or reading the same value for ``flat_s``
  (an electrode off: a live EMG always carries its noise);
- ``sensor_consistency``: the footplate's ZMP against the COG of the encoders' kinematics,
  low-passed over ``consistency_s``: at rest, and on average over any motion that starts and
  ends at rest (p = x - z x'' / g), they agree; a gap over ``consistency_m`` is a sensor
  that lies;
- ``sensor_noise``: the encoders' noise, the rms of the measured angles' second difference
  theta[k] - 2 theta[k-1] + theta[k-2] (sqrt(6) sigma for a white noise sigma; a motion's
  own part, theta'' dt^2, is under 5e-5 rad at 1 kHz) low-passed over ``noise_filter_s``,
  beyond ``noise_factor`` times what the encoders' specified noise ``encoder_noise_rad``
  gives: an encoder out of its specification (measured, 3x the noise made the planned
  sit-stand cycle's true ZMP jitter by +-13 mm about a plan 10 mm inside the heel edge: it
  tipped with nothing else to read).

The support region is the footplate's (``exotraj.model.Footplate.sagittal_support_m``), the
one ``exotraj.checks`` scores. The thresholds sit outside what nominal runs reach (20 noise
seeds of every shipped exercise: the acceptance tests), so the supervisor fires on faults,
not on noise. The safe stop itself (a stop reference the loop tracks) is the simulator's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from exotraj.control.low_pass import LowPass
from exotraj.errors import ExotrajError
from exotraj.model import GRAVITY_M_S2

__all__ = ["SelfTestRefused", "Supervisor", "SupervisorSettings", "self_test"]


class SelfTestRefused(ExotrajError):
    """The device's self-test found a fault that forbids the start (the outcome refused)."""


@dataclass(frozen=True, slots=True)
class SupervisorSettings:
    """The supervisor's thresholds (module docstring) and the safe stop's targets:
    ``stop_speed_rad_s`` within ``stop_time_s`` [rad/s, s], reached through a critically
    damped stop reference of time constant ``stop_time_constant_s`` [s]."""

    joint_tolerance_rad: float = 0.02
    saturation_s: float = 0.05
    zmp_margin_m: float = 0.0
    zmp_filter_s: float = 0.02
    capture_margin_m: float = 0.025
    plan_zone_m: float = 0.02
    plan_excess_m: float = 0.02
    emg_range_nm: float = 300.0
    emg_rate_nm_s: float = 3.0e4
    flat_s: float = 0.05
    consistency_m: float = 0.04
    consistency_s: float = 0.5
    feet_settle_s: float = 0.5
    stop_speed_rad_s: float = 0.1
    stop_time_s: float = 1.0
    stop_time_constant_s: float = 0.2
    weight_tolerance: float = 0.1
    encoder_noise_rad: float = 1e-4
    noise_factor: float = 2.0
    noise_filter_s: float = 0.1

    def __post_init__(self) -> None:
        for name in self.__slots__:  # type: ignore[attr-defined]
            value = getattr(self, name)
            if not (math.isfinite(value) and (value > 0 or name == "zmp_margin_m" and value == 0)):
                raise ExotrajError(f"SupervisorSettings.{name} = {value!r}: expected > 0 "
                                   "(zmp_margin_m >= 0)")


def self_test(required_nm: np.ndarray, available_nm: np.ndarray,
              joint_names: tuple[str, ...], model_mass_kg: float, measured_mass_kg: float,
              tolerance: float = 0.1) -> None:
    """Refuse (``SelfTestRefused``) when a motor can deliver less than the plan's largest
    |torque| on its joint [N m] (``required_nm`` (n_samples, n), ``available_nm`` (n,)), or
    when the weighed mass differs from the model's by more than ``tolerance`` [kg, -]."""
    error = measured_mass_kg / model_mass_kg - 1.0
    if abs(error) > tolerance:
        raise SelfTestRefused(f"self-test: the sensors weigh {measured_mass_kg:.1f} kg, the "
                              f"model {model_mass_kg:.1f} kg ({100 * error:+.0f} %): enter "
                              "the patient's real mass")
    need = np.max(np.abs(np.asarray(required_nm)), axis=0)
    short = [f"{j}: needs {r:.1f} N m, delivers {a:.1f} N m"
             for j, r, a in zip(joint_names, need, available_nm, strict=True) if r > a]
    if short:
        raise SelfTestRefused("self-test: a motor cannot carry the plan (" + "; ".join(short)
                              + ")")


class Supervisor:
    """The per-cycle watch of one run (module docstring) at ``dt_s`` [s]: joint ranges
    ``lower_rad``/``upper_rad``, motor limits ``limit_nm`` (the command's saturation),
    ``support_m`` the footplate's (heel, toe) x [m]."""

    def __init__(self, settings: SupervisorSettings, lower_rad: np.ndarray,
                 upper_rad: np.ndarray, limit_nm: np.ndarray, support_m: tuple[float, float],
                 dt_s: float) -> None:
        s = self.settings = settings
        self._lower = (np.asarray(lower_rad) - s.joint_tolerance_rad).tolist()
        self._upper = (np.asarray(upper_rad) + s.joint_tolerance_rad).tolist()
        self._limit = (0.999 * np.asarray(limit_nm)).tolist()
        self._lo, self._hi = support_m
        self._dt = dt_s
        self._saturated = [0] * len(self._lower)
        self._saturation_samples = int(round(s.saturation_s / dt_s))
        self._flat = [0] * len(self._lower)
        self._flat_samples = int(round(s.flat_s / dt_s))
        self._rate = s.emg_rate_nm_s * dt_s
        self._last_emg: list[float] | None = None
        self._gap = LowPass(s.consistency_s, dt_s, initial=0.0)
        self._zmp = LowPass(s.zmp_filter_s, dt_s)
        self._on_feet = 0
        self._settle = int(round(s.feet_settle_s / dt_s))
        # the mean square of the angles' second difference, from the specification's
        self._noise = LowPass(s.noise_filter_s, dt_s, initial=6.0 * s.encoder_noise_rad**2)
        self._noise_limit = 6.0 * (s.noise_factor * s.encoder_noise_rad) ** 2
        self._last_angles: tuple[list[float], list[float]] | None = None

    def set_support(self, support_m: tuple[float, float]) -> None:
        """The support's (lo, hi) edges from now on [m] (the frontal loop's changes with its
        contact mode)."""
        self._lo, self._hi = support_m

    def watch(self, angle: list[float], command: list[float], emg: list[float],
              com: tuple[float, float, float], zmp_m: float, com_enc_x_m: float,
              on_feet: bool, zmp_ref_m: float | None = None) -> str | None:
        """The first violation of this cycle (None: none). ``angle`` measured [rad];
        ``command`` the motors' [N m]; ``emg`` y_o [N m]; ``com``: the filter's x^ [m], x'^
        [m/s] and the COG height [m]; ``zmp_m`` the footplate's measured ZMP [m];
        ``com_enc_x_m`` the COG of the encoders' kinematics [m]; ``on_feet``: not seated (the
        seat then holds the patient); ``zmp_ref_m``: the plan's ZMP reference p_r [m] (None:
        no plan rule)."""
        self._on_feet = self._on_feet + 1 if on_feet else 0
        if on_feet:
            self._zmp.update(zmp_m)
        else:
            self._zmp.reset()
        return (self._joints(angle) or self._torques(command) or self._emg(emg)
                or self._encoder_noise(angle)
                or (self._balance(com, zmp_m, com_enc_x_m, zmp_ref_m)
                    if self._on_feet > self._settle else None))

    def _encoder_noise(self, angle: list[float]) -> str | None:
        last = self._last_angles
        self._last_angles = (angle, last[0]) if last is not None else (angle, angle)
        if last is None:
            return None
        one, two = last
        square = sum((a - 2.0 * b + c) ** 2 for a, b, c in zip(angle, one, two, strict=True))
        mean_square = self._noise.update(square / len(angle))
        if mean_square > self._noise_limit:
            factor = math.sqrt(mean_square / 6.0) / self.settings.encoder_noise_rad
            return (f"sensor_noise: the encoders' noise {factor:.1f} times their "
                    "specification")
        return None

    def _joints(self, angle: list[float]) -> str | None:
        for i, (a, lo, hi) in enumerate(zip(angle, self._lower, self._upper, strict=True)):
            if a < lo or a > hi:
                return f"joint_limits: joint {i} at {a:+.3f} rad, outside its range"
        return None

    def _torques(self, command: list[float]) -> str | None:
        for i, (u, lim) in enumerate(zip(command, self._limit, strict=True)):
            self._saturated[i] = self._saturated[i] + 1 if abs(u) >= lim else 0
            if self._saturated[i] >= self._saturation_samples:
                return (f"torque_saturation: motor {i} at its limit {lim:.1f} N m for "
                        f"{self.settings.saturation_s:g} s")
        return None

    def _emg(self, emg: list[float]) -> str | None:
        last, self._last_emg = self._last_emg, list(emg)
        for i, e in enumerate(emg):
            if abs(e) > self.settings.emg_range_nm:
                return f"emg_range: channel {i} reads {e:.1f} N m"
            if last is None:
                continue
            step = abs(e - last[i])
            if step > self._rate:
                return f"emg_rate: channel {i} jumped {step:.1f} N m in one cycle"
            self._flat[i] = self._flat[i] + 1 if step == 0.0 else 0
            if self._flat[i] >= self._flat_samples:
                return f"emg_flat: channel {i} flat for {self.settings.flat_s:g} s"
        return None

    def _balance(self, com: tuple[float, float, float], zmp_m: float,
                 com_enc_x_m: float, zmp_ref_m: float | None) -> str | None:
        s, lo, hi = self.settings, self._lo, self._hi
        zmp = self._zmp.value
        zmp = zmp_m if zmp is None else zmp
        if not lo + s.zmp_margin_m <= zmp <= hi - s.zmp_margin_m:
            return f"zmp_margin: measured ZMP {1000 * zmp:+.1f} mm at the support's edge"
        if zmp_ref_m is not None and (
                zmp < lo + s.plan_zone_m and zmp_ref_m - zmp > s.plan_excess_m
                or zmp > hi - s.plan_zone_m and zmp - zmp_ref_m > s.plan_excess_m):
            return (f"zmp_margin: measured ZMP {1000 * zmp:+.1f} mm near the support's edge, "
                    f"{1000 * abs(zmp - zmp_ref_m):.1f} mm beyond the plan's")
        x, xd, z = com
        capture = x + xd / math.sqrt(GRAVITY_M_S2 / max(z, 0.1))
        if not lo + s.capture_margin_m <= capture <= hi - s.capture_margin_m:
            return f"zmp_margin: capture point {1000 * capture:+.1f} mm at the support's edge"
        gap = self._gap.update(zmp_m - com_enc_x_m)
        if abs(gap) > s.consistency_m:
            return (f"sensor_consistency: footplate ZMP {1000 * gap:+.1f} mm from the "
                    "encoders' COG (low-passed)")
        return None
