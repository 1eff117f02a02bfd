"""The frontal closed loop's log: one preallocated array per logged quantity, one row per
sample, written in place by the loop (``simulator._log_sample``) and turned into a
``FrontalResult`` once at the end (no per-sample lists or copies)."""

from __future__ import annotations

import numpy as np

from exotraj.model.frontal.dynamics import FrontalDynamics
from exotraj.simulation.frontal.result import FrontalResult

__all__ = ["FrontalLog"]


class FrontalLog:
    """Room for ``n_samples`` samples of a model with ``n_joints`` joints; ``n`` rows written.

    Per sample: t [s]; q, v, tau (motor), ref (joint reference) [rad, rad/s, N m, rad];
    stance ("double" or the stance side); com [m] (3); zmp, szmp (whole and stance foot's
    centre of pressure) [m] (2); cp (capture point y) [m]; foot, foot_ref (the free foot's
    sole point and its reference) [m] (3); force (the floor's force on the free foot) [N] (3);
    sfz, ffz (vertical reaction of the stance and the free foot) [N]; dist (ankle
    disturbance) [N m]; inh (inhibitor on); support (lo, hi) [m]; zmp_plan (x, y) [m]."""

    def __init__(self, n_samples: int, n_joints: int) -> None:
        n, nj = n_samples, n_joints
        self.n = 0
        self.t = np.empty(n)
        self.q, self.v, self.tau, self.ref = (np.empty((n, nj)) for _ in range(4))
        self.stance: list[str] = []
        self.com, self.foot, self.foot_ref, self.force = (np.empty((n, 3)) for _ in range(4))
        self.zmp, self.szmp, self.support, self.zmp_plan = (np.empty((n, 2)) for _ in range(4))
        self.cp, self.sfz, self.ffz, self.dist = (np.empty(n) for _ in range(4))
        self.inh = np.zeros(n, dtype=bool)

    def result(self, dyn: FrontalDynamics, switches: list[tuple[float, str]],
               lost: tuple[float, str] | None, inhibitor: bool, exercise: str, scenario: str,
               zmp_ref_y_m: np.ndarray, wall_time_s: float) -> FrontalResult:
        """The ``n`` rows written as a ``FrontalResult``."""
        n = self.n
        return FrontalResult(
            exercise=exercise,
            scenario=scenario,
            binding=dyn.binding,
            inhibitor=inhibitor,
            time_s=self.t[:n],
            joint_names=dyn.robot.joint_names,
            angle_rad=self.q[:n],
            velocity_rad_s=self.v[:n],
            motor_torque_nm=self.tau[:n],
            reference_rad=self.ref[:n],
            stance=tuple(self.stance),
            com_m=self.com[:n],
            zmp_m=self.zmp[:n],
            stance_zmp_m=self.szmp[:n],
            capture_point_y_m=self.cp[:n],
            foot_m=self.foot[:n],
            foot_ref_m=self.foot_ref[:n],
            contact_force_n=self.force[:n],
            stance_fz_n=self.sfz[:n],
            free_fz_n=self.ffz[:n],
            disturbance_nm=self.dist[:n],
            inhibited=self.inh[:n],
            support_y_m=self.support[:n],
            stance_ankle_y_m=dyn.stance_ankle_y_m,
            switch_times_s=tuple(s[0] for s in switches),
            switch_kinds=tuple(s[1] for s in switches),
            equilibrium_kept=lost is None,
            lost_at_s=None if lost is None else lost[0],
            lost_direction=None if lost is None else lost[1],
            zmp_plan_m=self.zmp_plan[:n],
            zmp_ref_y_m=zmp_ref_y_m,
            wall_time_s=wall_time_s,
        )
