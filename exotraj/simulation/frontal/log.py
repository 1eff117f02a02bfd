"""The frontal closed loop's log: preallocated arrays, one row per sample, written in place by
the loop (``simulator._log_sample``) and turned into a ``FrontalResult`` once at the end (no
per-sample copies). The per-sample floats are ONE tuple per sample, appended to ``rows``
(the columns ``VALUE_COLUMNS``; a row write per quantity, or a 28-float row into an array,
costs more), made one array at the end."""

from __future__ import annotations

import numpy as np

from exotraj.model.frontal.dynamics import REACTION_VALUES, FrontalDynamics
from exotraj.simulation.frontal.result import FrontalResult

__all__ = ["VALUE_COLUMNS", "FrontalLog"]

#: The columns of ``FrontalLog.values``: t [s]; the ground reaction's
#: (``model.frontal.dynamics.REACTION_VALUES``: whole and stance foot's centre of pressure,
#: the vertical reactions, the free foot's sole point, the COG and its velocity); the floor's
#: force on the free foot (x, y, z) [N]; the capture point y [m]; the ankle disturbance [N m];
#: the support (lo, hi) [m]; the plan's zmp (x, y) [m]; the free foot's reference (x, y, z) [m].
VALUE_COLUMNS = ("t_s", *REACTION_VALUES, "force_x_n", "force_y_n", "force_z_n",
                 "capture_point_y_m", "disturbance_nm", "support_lo_m", "support_hi_m",
                 "zmp_plan_x_m", "zmp_plan_y_m", "foot_ref_x_m", "foot_ref_y_m", "foot_ref_z_m")
_COLUMN = {name: i for i, name in enumerate(VALUE_COLUMNS)}


def _columns(first: str, count: int = 1) -> slice | int:
    i = _COLUMN[first]
    return i if count == 1 else slice(i, i + count)


class FrontalLog:
    """Room for ``n_samples`` samples of a model with ``n_joints`` joints; ``n`` rows written.

    Per sample: q, v, tau (motor), ref (joint reference) [rad, rad/s, N m, rad]; stance
    ("double" or the stance side); inh (inhibitor on); ``rows``: the floats of
    ``VALUE_COLUMNS``."""

    def __init__(self, n_samples: int, n_joints: int) -> None:
        n, nj = n_samples, n_joints
        self.n = 0
        self.q, self.v, self.tau, self.ref = (np.empty((n, nj)) for _ in range(4))
        self.stance: list[str] = []
        self.rows: list[tuple[float, ...]] = []
        self._values: np.ndarray | None = None
        self.inh = np.zeros(n, dtype=bool)

    def column(self, first: str, count: int = 1) -> np.ndarray:
        """The ``n`` rows written of the column ``first`` (and the ``count`` - 1 after it)."""
        if self._values is None or len(self._values) != len(self.rows):
            self._values = np.array(self.rows, dtype=float).reshape(-1, len(VALUE_COLUMNS))
        return self._values[: self.n, _columns(first, count)]

    def result(self, dyn: FrontalDynamics, switches: list[tuple[float, str]],
               lost: tuple[float, str] | None, inhibitor: bool, exercise: str, scenario: str,
               zmp_ref_y_m: np.ndarray, wall_time_s: float) -> FrontalResult:
        """The ``n`` rows written as a ``FrontalResult``."""
        n, col = self.n, self.column
        return FrontalResult(
            exercise=exercise,
            scenario=scenario,
            binding=dyn.binding,
            inhibitor=inhibitor,
            time_s=col("t_s"),
            joint_names=dyn.robot.joint_names,
            angle_rad=self.q[:n],
            velocity_rad_s=self.v[:n],
            motor_torque_nm=self.tau[:n],
            reference_rad=self.ref[:n],
            stance=tuple(self.stance),
            com_m=col("com_x_m", 3),
            zmp_m=col("zmp_x_m", 2),
            stance_zmp_m=col("stance_zmp_x_m", 2),
            capture_point_y_m=col("capture_point_y_m"),
            foot_m=col("foot_x_m", 3),
            foot_ref_m=col("foot_ref_x_m", 3),
            contact_force_n=col("force_x_n", 3),
            stance_fz_n=col("stance_fz_n"),
            free_fz_n=col("free_fz_n"),
            disturbance_nm=col("disturbance_nm"),
            inhibited=self.inh[:n],
            support_y_m=col("support_lo_m", 2),
            stance_ankle_y_m=dyn.stance_ankle_y_m,
            switch_times_s=tuple(s[0] for s in switches),
            switch_kinds=tuple(s[1] for s in switches),
            equilibrium_kept=lost is None,
            lost_at_s=None if lost is None else lost[0],
            lost_direction=None if lost is None else lost[1],
            zmp_plan_m=col("zmp_plan_x_m", 2),
            zmp_ref_y_m=zmp_ref_y_m,
            wall_time_s=wall_time_s,
        )
