"""The frontal closed loop: switched dynamics + gain-scheduled controller + inhibitor.

One loop at ``STEP_S`` (1 ms): the controller runs every step (control period = 1 ms), then
one RK4 step of the plant. After each step the contact is checked on the MEASURED state, with
hysteresis so that the patient's EMG noise cannot make the foot chatter on the floor:

- double stance: the contact opens (single stance) when the vertical reaction on the free foot
  reaches <= 0 while the controller unloads it (``FrontalController.unloading``: the planned
  lift-off, detected at the sample where the force reaches zero), or when it stays <= 0 for
  ``LIFTOFF_HOLD_S`` otherwise (a sustained pull does lift the foot; the transient of the
  motors catching up after an impact, two motor time constants, does not);
- single stance: touchdown (plastic impact, ``FrontalDynamics.touchdown``; double stance) when
  the controller is setting the free foot down (``FrontalController.setting_down``) and it is
  within ``TOUCHDOWN_DEPTH_M`` of the floor (above or below, however it moves), or when it
  lands: ``TOUCHDOWN_DEPTH_M`` below the floor and moving down faster than
  ``TOUCHDOWN_SPEED_M_S``, or pressed ``TOUCHDOWN_PRESS_M`` into it. A slower, shallower
  graze is the sole's compliance brushing the floor, not a landing.

The controller's clearance floor (``frontal_control.CLEARANCE_M``) keeps the free foot off the
floor in single stance, so that a graze does not happen in the shipped protocols; with the
hold of ``MIN_DWELL_S`` after an early touchdown, every stay outlasts the dwell-time bound of
``frontal_switching`` unless the foot truly lands.

Equilibrium ([0076]): in single stance the COG, the capture point y_c + y_c'/omega
(omega = sqrt(g/z_c)) and the stance foot's centre of pressure must stay within the stance
foot's width; in double stance within the two feet's hull. The first sample outside ends the
run (the fall) and is reported as ``lost_at_s`` and ``lost_direction`` ("left"/"right").
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from exotraj.control.frontal.controller import FrontalController
from exotraj.control.frontal.inhibitor import FrontalInhibitor
from exotraj.model.frontal.dynamics import GRAVITY_M_S2, STEP_S, FrontalDynamics

__all__ = [
    "LIFTOFF_HOLD_S",
    "LIFT_HOLD_FRACTION",
    "STANCE_CODES",
    "TOUCHDOWN_DEPTH_M",
    "TOUCHDOWN_PRESS_M",
    "TOUCHDOWN_SPEED_M_S",
    "FrontalInputs",
    "FrontalResult",
    "run_frontal",
]

#: The ``stance`` CSV column: 0 double stance, 1 on the right foot, 2 on the left foot.
STANCE_CODES = {"double": 0.0, "right": 1.0, "left": 2.0}
#: The lift error is measured where the foot's reference is at least this fraction of its
#: highest (the hold at the top, not the moving ramps) [-].
LIFT_HOLD_FRACTION = 0.95
#: A run lifts the foot if its reference rises at least this high [m].
_MIN_LIFT_M = 1e-3

#: The free foot touches down when its sole is this far below the floor [m]: the compliance of
#: sole and footplate (a foot leaving the floor tangentially would otherwise "touch down" on
#: round-off, every step).
TOUCHDOWN_DEPTH_M = 5e-4
#: Outside a planned set-down, the foot lands when it comes down faster than this [m/s]
#: (its slow noise-driven motion about the clearance is a few mm/s) ...
TOUCHDOWN_SPEED_M_S = 0.02
#: ... or is pressed this far into the floor [m] (twice the sole's compliance
#: ``TOUCHDOWN_DEPTH_M``: the foot cannot go through the floor).
TOUCHDOWN_PRESS_M = 1e-3
#: Outside the controller's unloading, the contact opens when the vertical reaction stays
#: <= 0 this long [s]: two motor time constants (10 ms), the time the motors take to hand the
#: single-stance torque over to the double-stance one after an impact.
LIFTOFF_HOLD_S = 0.02


def _zero(t: float) -> float:
    return 0.0


def _zero2(t: float) -> np.ndarray:
    return np.zeros(2)


@dataclass(frozen=True, slots=True)
class FrontalInputs:
    """What acts on the loop besides the references, as functions of time [s]:
    ankle_disturbance_nm: external torque on the stance ankle roll [N m]; patient_ankle_nm:
    the patient's stance-ankle roll torque intention from EMG [N m], input of the ankle's
    compliance (it moves the ankle reference); patient_foot_force_n: the
    patient's intended free-foot force (y, z) from EMG [N], input of the admittance;
    patient_joint_nm: the patient's muscle torque acting on the joints [N m] (nq,) or 0 (the
    frontal H-infinity design's patient, ``frontal_designed``)."""

    ankle_disturbance_nm: Callable[[float], float] = _zero
    patient_ankle_nm: Callable[[float], float] = _zero
    patient_foot_force_n: Callable[[float], np.ndarray] = _zero2
    patient_joint_nm: Callable[[float], np.ndarray | float] = _zero


@dataclass(frozen=True, slots=True)
class FrontalResult:
    """A frontal closed-loop run, one row per control period; arrays (n_samples, ...).

    angle_rad, velocity_rad_s, motor_torque_nm: joints (n, n_joints) [rad], [rad/s], [N m] (motor);
    reference_rad: joint references; stance: "double" or the stance side per sample; com_m
    (n, 3), zmp_m (n, 2) (whole ground reaction), stance_zmp_m (n, 2), capture_point_y_m (n,),
    foot_m / foot_ref_m (n, 3) [m]; contact_force_n (n, 3) on the free foot; stance_fz_n,
    free_fz_n (n,) [N]; disturbance_nm (n,); inhibited (n,) bool; switch_times_s and
    switch_kinds ("double->single", "single->double"); support_y_m (n, 2) the region checked;
    zmp_ref_m (n, 2) the plan's ZMP [m]; wall_time_s the run's wall-clock time [s].
    ``summary()`` and ``columns()`` are the command line's report and CSV.
    """

    exercise: str
    scenario: str
    binding: str
    inhibitor: bool
    time_s: np.ndarray
    joint_names: tuple[str, ...]
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    motor_torque_nm: np.ndarray
    reference_rad: np.ndarray
    stance: tuple[str, ...]
    com_m: np.ndarray
    zmp_m: np.ndarray
    stance_zmp_m: np.ndarray
    capture_point_y_m: np.ndarray
    foot_m: np.ndarray
    foot_ref_m: np.ndarray
    contact_force_n: np.ndarray
    stance_fz_n: np.ndarray
    free_fz_n: np.ndarray
    disturbance_nm: np.ndarray
    inhibited: np.ndarray
    support_y_m: np.ndarray
    stance_ankle_y_m: float
    switch_times_s: tuple[float, ...]
    switch_kinds: tuple[str, ...]
    equilibrium_kept: bool
    lost_at_s: float | None
    lost_direction: str | None
    zmp_ref_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    wall_time_s: float = 0.0
    notes: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        for name in (
            "time_s",
            "angle_rad",
            "velocity_rad_s",
            "motor_torque_nm",
            "reference_rad",
            "com_m",
            "zmp_m",
            "stance_zmp_m",
            "capture_point_y_m",
            "foot_m",
            "foot_ref_m",
            "contact_force_n",
            "stance_fz_n",
            "free_fz_n",
            "disturbance_nm",
            "inhibited",
            "support_y_m",
            "zmp_ref_m",
        ):
            arr = np.array(getattr(self, name))
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def n_samples(self) -> int:
        return len(self.time_s)

    @property
    def zmp_min_m(self) -> float:
        """Smallest ZMP y [m] (stance foot's CoP in single stance, the whole in double)."""
        return float(self._zmp_y().min())

    @property
    def zmp_max_m(self) -> float:
        return float(self._zmp_y().max())

    def _zmp_y(self) -> np.ndarray:
        single = np.array([s != "double" for s in self.stance])
        return np.where(single, self.stance_zmp_m[:, 1], self.zmp_m[:, 1])

    @property
    def single_stance(self) -> np.ndarray:
        return np.array([s != "double" for s in self.stance])

    @property
    def foot_lift_error_m(self) -> float | None:
        """Largest |foot z - reference z| [m] while the reference is within
        ``LIFT_HOLD_FRACTION`` of its top (None if the foot is not lifted)."""
        z_ref = self.foot_ref_m[:, 2]
        top = float(z_ref.max()) if len(z_ref) else 0.0
        if top < _MIN_LIFT_M:
            return None
        hold = z_ref >= LIFT_HOLD_FRACTION * top
        return float(np.abs(self.foot_m[hold, 2] - z_ref[hold]).max())

    def summary(self) -> dict[str, object]:
        """The run's figures as plain Python values (JSON-ready): lengths [m], times [s];
        ``real_time_factor`` simulated / wall-clock time [-]."""
        simulated = float(self.time_s[-1]) if self.n_samples else 0.0
        return {
            "exercise": self.exercise,
            "scenario": self.scenario,
            "binding": self.binding,
            "inhibitor": self.inhibitor,
            "duration_s": simulated,
            "zmp_min_m": self.zmp_min_m,
            "zmp_max_m": self.zmp_max_m,
            "equilibrium_kept": self.equilibrium_kept,
            "lost_at_s": self.lost_at_s,
            "lost_direction": self.lost_direction,
            "capture_point_min_m": float(self.capture_point_y_m.min()),
            "capture_point_max_m": float(self.capture_point_y_m.max()),
            "com_y_min_m": float(self.com_m[:, 1].min()),
            "com_y_max_m": float(self.com_m[:, 1].max()),
            "stance_ankle_y_m": self.stance_ankle_y_m,
            "foot_lift_error_m": self.foot_lift_error_m,
            "switch_times_s": list(self.switch_times_s),
            "switch_kinds": list(self.switch_kinds),
            "inhibitor_active_s": float(np.count_nonzero(self.inhibited) * STEP_S),
            "real_time_factor": simulated / self.wall_time_s if self.wall_time_s > 0 else None,
        }

    def columns(self) -> dict[str, np.ndarray]:
        """CSV columns, each (n_samples,): time_s; per joint <joint>_rad, <joint>_rad_s,
        <joint>_motor_nm; com_x/y/z_m; zmp_x/y_m (stance foot's CoP in single stance, the
        whole reaction's in double); zmp_ref_y_m (plan); foot_x/y/z_m; stance (float code,
        ``STANCE_CODES``: 0 double, 1 right, 2 left); inhibitor_on (0/1)."""
        single = self.single_stance[:, None]
        zmp = np.where(single, self.stance_zmp_m, self.zmp_m)
        cols: dict[str, np.ndarray] = {"time_s": self.time_s}
        for j, name in enumerate(self.joint_names):
            cols[f"{name}_rad"] = self.angle_rad[:, j]
            cols[f"{name}_rad_s"] = self.velocity_rad_s[:, j]
            cols[f"{name}_motor_nm"] = self.motor_torque_nm[:, j]
        for i, axis in enumerate("xyz"):
            cols[f"com_{axis}_m"] = self.com_m[:, i]
        cols["zmp_x_m"], cols["zmp_y_m"] = zmp[:, 0], zmp[:, 1]
        ref = self.zmp_ref_m if len(self.zmp_ref_m) == self.n_samples else np.full_like(zmp, np.nan)
        cols["zmp_ref_y_m"] = ref[:, 1]
        for i, axis in enumerate("xyz"):
            cols[f"foot_{axis}_m"] = self.foot_m[:, i]
        cols["stance"] = np.array([STANCE_CODES[s] for s in self.stance])
        cols["inhibitor_on"] = self.inhibited.astype(float)
        return {k: np.asarray(v, dtype=float) for k, v in cols.items()}


def _capture_point(dyn: FrontalDynamics, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, float]:
    com = dyn.com(q)
    vel = dyn.com_velocity(q, v)
    return com, float(com[1] + vel[1] / np.sqrt(GRAVITY_M_S2 / com[2]))


def run_frontal(
    dyn: FrontalDynamics,
    controller: FrontalController,
    inputs: FrontalInputs,
    *,
    inhibitor: FrontalInhibitor | None,
    exercise: str,
    scenario: str,
    duration_s: float | None = None,
    half_width_m: float = 0.05,
    ankle_stiffness_nm_rad: float | None = None,
) -> FrontalResult:
    """Simulate the closed loop from the plan's first sample (module docstring)."""
    wall_start = time.perf_counter()
    ref = controller.ref
    duration = ref.duration_s if duration_s is None else duration_s
    n_steps = int(round(duration / STEP_S))
    nq = dyn.model.nv
    q, v = ref.sample("q", 0.0).copy(), ref.sample("v", 0.0).copy()
    double = ref.is_double(0.0)
    if double:
        dyn.set_anchor(dyn.foot_position(q) * np.array([1.0, 1.0, 0.0]))
    tau_m = ref.sample("tau", 0.0).copy()
    controller.command(0.0, q, v, double)
    rows: dict[str, list] = {
        k: []
        for k in (
            "t",
            "q",
            "v",
            "tau",
            "ref",
            "stance",
            "com",
            "zmp",
            "szmp",
            "cp",
            "foot",
            "foot_ref",
            "force",
            "sfz",
            "ffz",
            "dist",
            "inh",
            "support",
            "zmp_ref",
        )
    }
    switches: list[tuple[float, str]] = []
    stance_y = dyn.stance_ankle_y_m
    free_y = -stance_y
    lost_at, lost_dir = None, None
    pull_since: float | None = None
    for k in range(n_steps + 1):
        t = k * STEP_S
        a, force = dyn.acceleration(q, v, tau_m + _external(inputs, t, nq), double)
        reaction = dyn.ground_reaction(q, v, a, force)
        com, cp = _capture_point(dyn, q, v)
        foot = dyn.foot_position(q)
        active = False
        if inhibitor is not None:
            # A passive ankle's CoP only shows the motor's lag at the lift-off, not a patient's
            # action: the inhibitor watches the lean the patient asks for instead.
            passive = controller.passive_ankle
            zmp_y = None if passive else reaction.stance_zmp_m[1]
            lean = controller.ankle_offset_rad if passive else None
            active = inhibitor.update(t, com[1], cp, double, zmp_y, lean)
        # active implies an inhibitor; the test says so to the type checker.
        controller.ankle_override = (
            inhibitor.ankle_gains if active and inhibitor is not None else None
        )
        controller.update_admittance(
            inputs.patient_foot_force_n(t),
            STEP_S,
            frozen=active,
            stiffness_factor=inhibitor.stiffness_factor if inhibitor else 1.0,
            ankle_torque_nm=inputs.patient_ankle_nm(t),
        )
        q_ref, _ = controller.references(t)
        if double:
            lo, hi = min(stance_y, free_y) - half_width_m, max(stance_y, free_y) + half_width_m
        else:
            lo, hi = stance_y - half_width_m, stance_y + half_width_m
        zmp_y = reaction.zmp_m[1] if double else reaction.stance_zmp_m[1]
        rows["t"].append(t)
        rows["q"].append(q.copy())
        rows["v"].append(v.copy())
        rows["tau"].append(tau_m.copy())
        rows["ref"].append(q_ref.copy())
        rows["stance"].append("double" if double else dyn.stance)
        rows["com"].append(com)
        rows["zmp"].append(reaction.zmp_m)
        rows["szmp"].append(reaction.stance_zmp_m)
        rows["cp"].append(cp)
        rows["foot"].append(foot)
        rows["foot_ref"].append(
            ref.sample("foot", t)
            + np.r_[0.0, controller.foot_offset_m]
            + np.r_[0.0, 0.0, controller.foot_lift_m(t)]
        )
        rows["force"].append(force)
        rows["sfz"].append(reaction.stance_fz_n)
        rows["ffz"].append(reaction.free_fz_n)
        rows["dist"].append(inputs.ankle_disturbance_nm(t))
        rows["inh"].append(active)
        rows["support"].append((lo, hi))
        rows["zmp_ref"].append(ref.sample("zmp", t)[:2])
        for value in (com[1], cp, zmp_y):
            if not lo <= value <= hi:
                lost_at, lost_dir = t, "left" if value > hi else "right"
                break
        if lost_at is not None or k == n_steps:
            break
        u = controller.command(t, q, v, double)
        q, v, tau_m = dyn.step(q, v, tau_m, u, _external(inputs, t, nq), double)
        t_end = t + STEP_S
        if double:
            _, f_end = dyn.acceleration(q, v, tau_m + _external(inputs, t_end, nq), True)
            pull_since = (
                (pull_since if pull_since is not None else t_end) if f_end[2] <= 0.0 else None
            )
            if pull_since is not None and (
                controller.unloading(t_end) or t_end - pull_since >= LIFTOFF_HOLD_S - 1e-9
            ):
                double, pull_since = False, None
                switches.append((t_end, "double->single"))
        else:
            height = dyn.foot_position(q)[2]
            speed = dyn.foot_velocity(q, v)[2]
            # In a set-down, a foot within the sole's compliance of the floor is put down
            # whichever way it moves (waiting for it to press in and move down lets the
            # single-stance loop chase the plan's double stance, which leans on the foot's
            # force: 1.95 m / 110 kg step_machine, the stance hip at 200 N m, a fall).
            if (controller.setting_down(t_end) and height <= TOUCHDOWN_DEPTH_M) or (
                height <= -TOUCHDOWN_DEPTH_M
                and speed < 0.0
                and (speed <= -TOUCHDOWN_SPEED_M_S or height <= -TOUCHDOWN_PRESS_M)
            ):
                v = dyn.touchdown(q, v)
                double = True
                switches.append((t_end, "single->double"))
    return FrontalResult(
        exercise=exercise,
        scenario=scenario,
        binding=dyn.binding,
        inhibitor=inhibitor is not None,
        time_s=np.array(rows["t"]),
        joint_names=dyn.robot.joint_names,
        angle_rad=np.array(rows["q"]),
        velocity_rad_s=np.array(rows["v"]),
        motor_torque_nm=np.array(rows["tau"]),
        reference_rad=np.array(rows["ref"]),
        stance=tuple(rows["stance"]),
        com_m=np.array(rows["com"]),
        zmp_m=np.array(rows["zmp"]),
        stance_zmp_m=np.array(rows["szmp"]),
        capture_point_y_m=np.array(rows["cp"]),
        foot_m=np.array(rows["foot"]),
        foot_ref_m=np.array(rows["foot_ref"]),
        contact_force_n=np.array(rows["force"]),
        stance_fz_n=np.array(rows["sfz"]),
        free_fz_n=np.array(rows["ffz"]),
        disturbance_nm=np.array(rows["dist"]),
        inhibited=np.array(rows["inh"]),
        support_y_m=np.array(rows["support"]),
        stance_ankle_y_m=stance_y,
        switch_times_s=tuple(s[0] for s in switches),
        switch_kinds=tuple(s[1] for s in switches),
        equilibrium_kept=lost_at is None,
        lost_at_s=lost_at,
        lost_direction=lost_dir,
        zmp_ref_m=np.array(rows["zmp_ref"]),
        wall_time_s=time.perf_counter() - wall_start,
    )


def _external(inputs: FrontalInputs, t: float, nq: int) -> np.ndarray:
    ext = np.zeros(nq)
    ext[0] = inputs.ankle_disturbance_nm(t)
    return ext + inputs.patient_joint_nm(t)
