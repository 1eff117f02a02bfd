"""The primary law alone as a compiled ``Controller`` step (``build_law_function``), for the
closed loop's ``Controller`` seam (``exotraj.control.interface``), which hands a law the
estimator's and the inhibitor's outputs and the postural loop's corrected reference:

    exotraj_law(x_c, m, r) -> (x_c_next, u, flags)

with m = [theta_m [rad] (n), theta'_m [rad/s] (n), y_o [N m] (n), inhibition s],
r = [theta_ref + delta [rad] (n), theta'_ref + delta' [rad/s] (n), tau_ff [N m] (n)],
u = sat(u_m + tau_ff) [N m], flags = [saturated per joint (n), fault]: ``DiscreteLaw.step``
followed by the loop's saturation, built from the same primary block as the whole step
(``step_function._primary``). A fault (non-finite or out-of-range input) answers u = 0 and
the state held.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from exotraj.control.compiled.spec import StepSpec
from exotraj.control.compiled.step_function import _admitted, _primary, input_ranges

__all__ = ["build_law_function"]


def build_law_function(spec: StepSpec) -> ca.Function:
    """``exotraj_law(x_c, m, r) -> (x_c_next, u_nm, flags)`` (module docstring)."""
    n, ns = spec.robot.nq, spec.nominal.n_states
    xc, m, r = ca.SX.sym("x_c", ns), ca.SX.sym("m", 3 * n + 1), ca.SX.sym("r", 3 * n)
    level = m[3 * n]
    w = ca.vertcat(m[2 * n:3 * n], r[:n] - m[:n], r[n:2 * n] - m[n:2 * n])
    xc_next, y = _primary(spec, xc, w, level)
    limit = np.asarray(spec.robot.max_torque_nm, dtype=float)
    u = ca.fmin(ca.fmax(y[:n] + r[2 * n:], -limit), limit)
    m_lo, m_hi, r_lo, r_hi = input_ranges(spec)
    torque = r_hi[-n:]
    ok = ca.logic_and(
        _admitted(m, np.concatenate([m_lo[:3 * n], [0.0]]), np.concatenate([m_hi[:3 * n], [1.0]])),
        _admitted(r, np.concatenate([r_lo[3:3 + 2 * n], -torque]),
                  np.concatenate([r_hi[3:3 + 2 * n], torque])))
    u = ca.if_else(ok, u, ca.SX.zeros(n))
    xc_next = ca.if_else(ok, xc_next, xc)
    saturated = ca.vertcat(*[ca.fabs(u[i]) >= limit[i] for i in range(n)])
    return ca.Function("exotraj_law", [xc, m, r], [xc_next, u, ca.vertcat(saturated, 1 - ok)],
                       ["x_c", "m", "r"], ["x_c_next", "u_nm", "flags"])
