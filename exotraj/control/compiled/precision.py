"""The error bound of the single-precision (``float``) build of the C step against the
``double`` one: ``float_error_bound_nm``.

Where float round-off reaches the command. Every quantity carries a relative error of the unit
round-off eps = 2^-24 ~ 6e-8 per operation, so the commands' own terms (gravity, inertia,
the PD on errors of millidegrees) are off by eps x |u| ~ 1e-5 N m. One term is amplified: the
postural loop's rate delta' = (delta+ - delta) / dt (``_build_clik_step``) differences the
correction, which is computed next to the commanded posture theta_c = theta_ref + theta_o +
delta (|theta_c| up to the joint range's end) and so carries its absolute round-off
eps |theta_c|: divided by dt = 1 ms it becomes eps |theta_c| / dt ~ 1e-4 rad/s of velocity
reference, which the law's velocity-error gain K_d (the D block from theta'_ref - theta' to
u_m) turns into the command. Per joint j:

    |u_float - u_double|_j <= FLOAT_OPERATIONS x eps x sum_i |K_d,ji| max|theta_i| / dt,

with max|theta_i| the larger end of joint i's range and FLOAT_OPERATIONS = 4 the rounded
operations between theta_c and delta' (the sum theta_ref + theta_o + delta, the clamp's
bounds, the update delta + dt (...), the difference). Events (inhibitor, saturation) agree
unless a signal is within that bound of its threshold.
"""

from __future__ import annotations

import numpy as np

from exotraj.control.compiled.spec import StepSpec

__all__ = ["FLOAT_EPSILON", "FLOAT_OPERATIONS", "float_error_bound_nm"]

#: The unit round-off of IEEE single precision [-].
FLOAT_EPSILON = 2.0**-24
#: Rounded operations between the commanded posture and delta' (module docstring) [-].
FLOAT_OPERATIONS = 4


def float_error_bound_nm(spec: StepSpec) -> np.ndarray:
    """Per joint, the bound on |u_float - u_double| [N m] (module docstring)."""
    n = spec.robot.nq
    laws = [spec.nominal] + ([spec.inhibited] if spec.inhibited is not None else [])
    k_d = np.max([np.abs(law.D[:n, 2 * n:3 * n]) for law in laws], axis=0)
    theta_max = np.maximum(np.abs(spec.robot.lower_rad), np.abs(spec.robot.upper_rad))
    return FLOAT_OPERATIONS * FLOAT_EPSILON * (k_d @ theta_max) / spec.dt_s
