"""The reduction of the full-order H-infinity controller to an implementable order.

The modes faster than a pole limit R are residualized (their DC gain moves into D), then
balanced truncation (python-control ``balred``) brings the rest to the order asked. On the
default patient this keeps the full-order norm down to 16 states and costs 21 % at 12 (1.178
vs gamma_opt 0.974): the copy structure of ``exotraj.design.structured`` does better at 12.
"""

from __future__ import annotations

import control
import numpy as np
from scipy import linalg

__all__ = ["reduce_controller"]


def reduce_controller(a, b, c, d, order: int, pole_limit_rad_s: float
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Residualize modes faster than ``pole_limit_rad_s``, then balanced-truncate to ``order``."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in (a, b, c, d))
    t, u, n_slow = linalg.schur(
        a, output="real", sort=lambda x, y: np.hypot(x, y) < pole_limit_rad_s
    )
    b_t, c_t = u.T @ b, c @ u
    t11, t12, t22 = t[:n_slow, :n_slow], t[:n_slow, n_slow:], t[n_slow:, n_slow:]
    # Decouple: [I X; 0 I] with T11 X - X T22 = -T12.
    x = linalg.solve_sylvester(t11, -t22, -t12)
    b1 = b_t[:n_slow] - x @ b_t[n_slow:]
    c1, c2 = c_t[:, :n_slow], c_t[:, :n_slow] @ x + c_t[:, n_slow:]
    d = d - (c2 @ np.linalg.solve(t22, b_t[n_slow:]) if n_slow < a.shape[0] else 0.0)
    if n_slow > order:
        red = control.balred(control.ss(t11, b1, c1, d), order, method="truncate")
        return red.A, red.B, red.C, red.D
    return t11, b1, c1, d
