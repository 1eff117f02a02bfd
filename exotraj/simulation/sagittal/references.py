"""The two kinds of references the closed loop follows, sampled at the control rate.

``keyframe_reference``: the patent's pre-programmed joint trajectory ([0118]-[0128]):
minimum-jerk between the protocol's keyframes, blind to balance; the COG/ZMP reference that
drives the postural loop is the Kajita preview controller's ([0103]) for the protocol's ZMP
targets (joined by minimum-jerk transitions), at the mean COG height of the keyframe path.

``planned_reference``: ``exotraj plan``'s balance-aware joint references and COG reference,
re-sampled at the control rate (cubic Hermite on angle and velocity, linear on acceleration).
The postural loop tracks the plan's full-model ZMP (``Plan.zmp_m``, ``zmp_plan_x_m``), the ZMP
those joint references produce, not the ZMP reference the plan was made for (``zmp_ref_x_m``,
``Plan.cog.zmp_ref_m``, kept to report the tracking against it): the two differ by the
angular-momentum and COG-height terms the cart-table leaves out (2.7 cm at most, 1.1 cm RMS in
the sit-stand cycle), and a postural loop driven toward the cart-table ZMP fights the plan
(measured: the cycle's ZMP margin fell from 17 to 9 mm with the loop on, 0.5 mm at 110 kg).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from exotraj.arrays import read_only
from exotraj.model import Robot
from exotraj.protocol import Protocol
from exotraj.reference.cart_table import discretize_cart_table
from exotraj.reference.minimum_jerk import minimum_jerk
from exotraj.reference.plan import Plan
from exotraj.reference.preview import compute_preview_gains, plan_preview
from exotraj.simulation.names import REFERENCE_KINDS

__all__ = ["REFERENCE_KINDS", "SimulationReference", "keyframe_reference", "planned_reference"]


@dataclass(frozen=True, slots=True)
class SimulationReference:
    """Joint references (n_samples, n_joints) [rad, rad/s, rad/s^2] and the COG reference
    (n_samples, 1) [m, m/s] at ``time_s`` (n_samples,) [s]; ``zmp_ref_x_m`` (n_samples, 1):
    the ZMP reference of the exercise (the protocol's targets joined by their transitions; a
    plan's ``cog.zmp_ref_m``) [m]; ``zmp_plan_x_m`` (n_samples, 1): the ZMP the postural loop
    tracks (the plan's full-model ZMP; for keyframe references the same as ``zmp_ref_x_m``)
    [m]; ``z_c_m``: the cart-table height [m]; ``kind``: "keyframe" or "planned";
    ``seat_force_n``: the planned seat force on the thighs (n_samples, 3) [N], None without a
    chair or a plan."""

    kind: str
    time_s: np.ndarray
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray
    com_x_m: np.ndarray
    com_vel_x_m_s: np.ndarray
    zmp_ref_x_m: np.ndarray
    zmp_plan_x_m: np.ndarray
    z_c_m: float
    seat_force_n: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.time_s)
        if self.seat_force_n is not None:
            object.__setattr__(self, "seat_force_n", read_only(self.seat_force_n))
        for name in ("time_s", "angle_rad", "velocity_rad_s", "acceleration_rad_s2", "com_x_m",
                     "com_vel_x_m_s", "zmp_ref_x_m", "zmp_plan_x_m"):
            arr = read_only(getattr(self, name))
            if arr.shape[0] != n:
                raise ValueError(f"SimulationReference.{name}: {arr.shape[0]} rows, not {n}")
            object.__setattr__(self, name, arr)

    @property
    def dt_s(self) -> float:
        return float(self.time_s[1] - self.time_s[0])

    def truncated(self, duration_s: float) -> SimulationReference:
        """The first ``duration_s`` [s] of this reference (itself if it is not longer)."""
        if self.time_s[-1] <= duration_s:
            return self
        m = int(round(duration_s / self.dt_s)) + 1
        fields = ("time_s", "angle_rad", "velocity_rad_s", "acceleration_rad_s2", "com_x_m",
                  "com_vel_x_m_s", "zmp_ref_x_m", "zmp_plan_x_m")
        seat = None if self.seat_force_n is None else self.seat_force_n[:m]
        return dataclasses.replace(self, **{name: getattr(self, name)[:m] for name in fields},
                                   seat_force_n=seat)

    @property
    def n_samples(self) -> int:
        return len(self.time_s)


def _time(duration_s: float, dt_s: float) -> np.ndarray:
    return np.arange(int(round(duration_s / dt_s)) + 1) * dt_s


def keyframe_reference(protocol: Protocol, robot: Robot, dt_s: float = 1e-3
                       ) -> SimulationReference:
    """Minimum-jerk joint keyframes and the preview COG reference (module docstring)."""
    t = _time(protocol.duration_s, dt_s)
    q, v, a = minimum_jerk(protocol.keyframe_times_s, protocol.keyframes_rad, t)
    zmp_ref = minimum_jerk(protocol.keyframe_times_s, protocol.zmp_targets_m[:, None], t)[0]
    data = robot.model.createData()
    z_c = float(np.mean([robot.com(qk, data)[2] for qk in q[:: max(1, len(t) // 200)]]))
    gains = compute_preview_gains(discretize_cart_table(z_c, dt_s))
    cog = plan_preview(zmp_ref, gains)
    return SimulationReference("keyframe", t, q, v, a, cog.com_m, cog.com_vel_m_s,
                               cog.zmp_ref_m, cog.zmp_ref_m, z_c)


def planned_reference(plan: Plan, dt_s: float = 1e-3) -> SimulationReference:
    """``exotraj plan``'s references at the control rate (module docstring)."""
    t = _time(plan.duration_s, dt_s)
    spline = CubicHermiteSpline(plan.time_s, plan.angle_rad, plan.velocity_rad_s, axis=0)
    q, v = spline(t), spline(t, 1)
    a = np.column_stack([np.interp(t, plan.time_s, plan.acceleration_rad_s2[:, j])
                         for j in range(plan.angle_rad.shape[1])])
    com = CubicHermiteSpline(plan.time_s, plan.cog.com_m, plan.cog.com_vel_m_s, axis=0)
    zmp = np.interp(t, plan.time_s, plan.zmp_m[:, plan.axis])[:, None]
    zmp_ref = np.interp(t, plan.time_s, plan.cog.zmp_ref_m[:, 0])[:, None]
    z_c = float(np.mean(plan.com_m[:, 2]))
    seat = None if plan.seat is None else np.column_stack(
        [np.interp(t, plan.time_s, plan.seat.seat_force_n[:, i]) for i in range(3)])
    return SimulationReference("planned", t, q, v, a, com(t), com(t, 1), zmp_ref, zmp, z_c,
                               seat)
