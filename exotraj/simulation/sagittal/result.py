"""``SimulationResult``: one closed-loop run, frozen; trajectories (n_samples, ...)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["SimulationResult"]

_ARRAYS = ("time_s", "angle_rad", "velocity_rad_s", "motor_torque_nm", "patient_torque_nm",
           "emg_nm", "external_torque_nm", "reference_angle_rad", "delta_rad", "offset_rad",
           "com_m", "zmp_x_m", "zmp_est_x_m", "zmp_ref_x_m", "zmp_plan_x_m", "com_ref_x_m",
           "ground_force_n", "inhibitor_on")


@dataclass(frozen=True, slots=True)
class SimulationResult:
    """A closed-loop simulation, sampled at the control rate and stopped where equilibrium
    was lost.

    angle_rad, velocity_rad_s [rad, rad/s]; motor_torque_nm C_m, patient_torque_nm C_o,
    emg_nm y_o, external_torque_nm t [N m]; reference_angle_rad theta_ref, delta_rad the
    postural perturbation, offset_rad the compliant offset theta_o [rad]: all (n, n_joints).
    com_m: whole-body COG (x, z) [m]; ground_force_n: (F_x, F_z) on both feet [N]; zmp_x_m,
    zmp_est_x_m, com_ref_x_m: (n, 1) [m]; zmp_ref_x_m: (n, 1) the exercise's ZMP reference [m]
    and zmp_plan_x_m: (n, 1) the ZMP the postural loop tracks (the plan's) [m]
    (``references.SimulationReference``); inhibitor_on: (n,) bool. lost_at_s / lost_direction
    ("backward" below the heel edge, "forward" beyond the toe edge) are None when kept.
    real_time_factor: simulated time / wall time of the loop. With a chair, zmp_x_m and
    ground_force_n are the feet's (the footplate's centre of pressure, what tips it),
    seat_contact (n, 5): the seat's force on the thighs (f_x, f_z) [N], the contact point
    (x, z) [m] and its penetration below the seat [m] (None: no chair). fault: the injected
    fault as ``name:size`` ("" none); supervisor: whether the safety supervisor watched;
    stopped_at_s / stop_reason: when and why it made a safe stop (None, "": it did not);
    stop_settled_at_s: when every joint speed was under 0.1 rad/s after it [s].
    """

    exercise: str
    scenario: str
    references: str
    joint_names: tuple[str, ...]
    support_m: tuple[float, float]
    posture_control: bool
    inhibitor: bool
    strategy: str
    time_s: np.ndarray
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    motor_torque_nm: np.ndarray
    patient_torque_nm: np.ndarray
    emg_nm: np.ndarray
    external_torque_nm: np.ndarray
    reference_angle_rad: np.ndarray
    delta_rad: np.ndarray
    offset_rad: np.ndarray
    com_m: np.ndarray
    zmp_x_m: np.ndarray
    zmp_est_x_m: np.ndarray
    zmp_ref_x_m: np.ndarray
    zmp_plan_x_m: np.ndarray
    com_ref_x_m: np.ndarray
    ground_force_n: np.ndarray
    inhibitor_on: np.ndarray
    lost_at_s: float | None
    lost_direction: str | None
    real_time_factor: float
    seed: int
    seat_contact: np.ndarray | None = None
    fault: str = ""
    supervisor: bool = False
    stopped_at_s: float | None = None
    stop_reason: str = ""
    stop_settled_at_s: float | None = None

    def __post_init__(self) -> None:
        n = len(self.time_s)
        for name in _ARRAYS:
            arr = np.array(getattr(self, name))
            if arr.shape[0] != n:
                raise ValueError(f"SimulationResult.{name}: {arr.shape[0]} rows, not {n}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        if self.seat_contact is not None:
            seat = np.array(self.seat_contact, dtype=float).reshape(n, 5)
            seat.setflags(write=False)
            object.__setattr__(self, "seat_contact", seat)

    @property
    def whole_zmp_x_m(self) -> np.ndarray:
        """(n, 1) the centre of pressure of the whole ground reaction, feet and seat [m] (the
        plan's ZMP and the cart-table's; = zmp_x_m without a chair)."""
        if self.seat_contact is None:
            return self.zmp_x_m
        fx, fz, x, z = self.seat_contact[:, :4].T
        feet_z = self.ground_force_n[:, 1]
        moment = -self.zmp_x_m[:, 0] * feet_z + z * fx - x * fz
        return (-moment / (feet_z + fz))[:, None]

    @property
    def seat_off_s(self) -> tuple[float, ...]:
        """The times the seat's contact was released [s] (the patient left the seat)."""
        if self.seat_contact is None:
            return ()
        loaded = self.seat_contact[:, 1] > 0.0
        return tuple(float(self.time_s[k]) for k in np.flatnonzero(loaded[:-1] & ~loaded[1:]) + 1)

    @property
    def touchdown_s(self) -> tuple[float, ...]:
        """The times the seat's contact was made [s] (the patient reached the seat)."""
        if self.seat_contact is None:
            return ()
        loaded = self.seat_contact[:, 1] > 0.0
        return tuple(float(self.time_s[k]) for k in np.flatnonzero(~loaded[:-1] & loaded[1:]) + 1)

    @property
    def equilibrium_kept(self) -> bool:
        return self.lost_at_s is None

    @property
    def run_outcome(self) -> str:
        """"lost" (equilibrium lost), "safe_stop" (the supervisor stopped it) or "kept"; a
        broken limit makes a run lost too (``exotraj.checks.report.outcome_of``)."""
        return ("lost" if self.lost_at_s is not None else
                "safe_stop" if self.stopped_at_s is not None else "kept")

    @property
    def n_samples(self) -> int:
        return len(self.time_s)

    @property
    def zmp_min_m(self) -> float:
        return float(np.min(self.zmp_x_m))

    @property
    def zmp_max_m(self) -> float:
        return float(np.max(self.zmp_x_m))

    @property
    def zmp_margin_m(self) -> float:
        """Smallest distance of the ZMP to an edge of the support region [m] (< 0: outside):
        on the feet alone, the feet's ZMP in the footplate; seated (the seat's contact
        loaded), the whole reaction's ZMP in the combined support, from the seat's contact to
        the toe edge."""
        lo, hi = self.support_m
        if self.seat_contact is None:
            return float(min(self.zmp_min_m - lo, hi - self.zmp_max_m))
        seated = self.seat_contact[:, 1] > 0.0
        feet = self.zmp_x_m[~seated, 0]
        whole = self.whole_zmp_x_m[seated, 0]
        back = np.minimum(self.seat_contact[seated, 2], lo)
        margins = [np.min(feet - lo), np.min(hi - feet)] if feet.size else []
        if whole.size:
            margins += [np.min(whole - back), np.min(hi - whole)]
        return float(min(margins))

    @property
    def zmp_rms_error_vs_plan_m(self) -> float:
        """RMS of ZMP - the plan's ZMP (what the postural loop tracks) over the run [m]."""
        return float(np.sqrt(np.mean((self.whole_zmp_x_m - self.zmp_plan_x_m) ** 2)))

    @property
    def zmp_rms_error_vs_reference_m(self) -> float:
        """RMS of ZMP - the exercise's ZMP reference over the run [m]."""
        return float(np.sqrt(np.mean((self.whole_zmp_x_m - self.zmp_ref_x_m) ** 2)))

    @property
    def angle_rms_tracking_error_rad(self) -> np.ndarray:
        """Per joint, RMS of theta - (theta_ref + delta + theta_o) [rad]: the primary loop's
        tracking of what it was commanded."""
        err = self.angle_rad - self.reference_angle_rad - self.delta_rad - self.offset_rad
        return np.sqrt(np.mean(err**2, axis=0))

    def summary(self) -> dict[str, object]:
        """The JSON fields of ``exotraj simulate --json``."""
        return {
            "exercise": self.exercise,
            "scenario": self.scenario,
            "references": self.references,
            "posture_control": self.posture_control,
            "inhibitor": self.inhibitor,
            "strategy": self.strategy,
            "zmp_min_m": self.zmp_min_m,
            "zmp_max_m": self.zmp_max_m,
            "zmp_margin_m": self.zmp_margin_m,
            "equilibrium_kept": self.equilibrium_kept,
            "lost_at_s": self.lost_at_s,
            "lost_direction": self.lost_direction,
            "zmp_rms_error_vs_plan_m": self.zmp_rms_error_vs_plan_m,
            "zmp_rms_error_vs_reference_m": self.zmp_rms_error_vs_reference_m,
            "angle_rms_tracking_error_rad": dict(zip(
                self.joint_names, map(float, self.angle_rms_tracking_error_rad), strict=True)),
            "duration_s": float(self.time_s[-1]),
            "real_time_factor": self.real_time_factor,
            "seed": self.seed,
        } | ({} if self.seat_contact is None else {
            "seat_off_s": list(self.seat_off_s), "touchdown_s": list(self.touchdown_s),
            "seat_force_min_n": float(self.seat_contact[:, 1].min()),
            "seat_penetration_max_m": float(self.seat_contact[:, 4].max())}) | ({} if not (
                self.fault or self.supervisor) else {
            "fault": self.fault, "supervisor": self.supervisor, "outcome": self.run_outcome,
            "stopped_at_s": self.stopped_at_s, "stop_reason": self.stop_reason,
            "stop_settled_at_s": self.stop_settled_at_s})
