"""The joint NLP's solution on its grid, sampled exactly between the nodes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["JointNodes"]


@dataclass(frozen=True, slots=True)
class JointNodes:
    """The NLP's solution on its grid: states (n_nodes, n_joints), jerk (n_intervals, n) and
    the free foot's contact force (n_nodes, 3) [N] (zeros without a foot)."""

    interval_s: float
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray
    jerk_rad_s3: np.ndarray
    contact_force_n: np.ndarray
    status: str
    iterations: int
    build_time_s: float
    solve_time_s: float

    def sample(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact angle, velocity and acceleration at ``time_s`` (piecewise-constant jerk)."""
        t = np.asarray(time_s, dtype=float)
        n_int = self.jerk_rad_s3.shape[0]
        k = np.clip(np.floor(t / self.interval_s + 1e-9).astype(int), 0, n_int - 1)
        tau = (t - k * self.interval_s)[:, None]
        q, v = self.angle_rad[k], self.velocity_rad_s[k]
        a, j = self.acceleration_rad_s2[k], self.jerk_rad_s3[k]
        return (q + tau * v + tau**2 / 2 * a + tau**3 / 6 * j, v + tau * a + tau**2 / 2 * j,
                a + tau * j)

    def sample_contact_force(self, time_s: np.ndarray) -> np.ndarray:
        """The free foot's contact force at ``time_s`` [N], linear between nodes."""
        nodes_t = np.arange(self.contact_force_n.shape[0]) * self.interval_s
        return np.column_stack([np.interp(time_s, nodes_t, self.contact_force_n[:, i])
                                for i in range(3)])
