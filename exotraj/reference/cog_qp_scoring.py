"""Scoring the plans of the whole-trajectory COG QP (``cog_qp``), and the ``InfeasiblePlan``
messages that say where, which bound and how much.

Every result is scored by re-simulating its jerk through the cart-table from the fixed initial
state, never by the solver's states (``find_axis_problem``): a ZMP outside the shrunk bounds by
more than ``ZMP_BOUND_TOLERANCE_M`` or an end state off rest on target by more than
``TERMINAL_TOLERANCE`` is a problem. Start/end targets outside the shrunk region, or an empty
region, are infeasible by physics before any solve (``check_targets``); an OSQP infeasibility
report is explained by its certificate's time span and by where the plan without the bounds
crosses them (``explain_infeasible``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from exotraj.errors import InfeasiblePlan
from exotraj.model.linear_plant import GRAVITY_M_S2
from exotraj.reference.cart_table import CartTable, CartTableTrajectory, simulate_cart_table

__all__ = [
    "CogPlanInfeasible",
    "TERMINAL_TOLERANCE",
    "ZMP_BOUND_TOLERANCE_M",
    "check_targets",
    "compute_plan_zmp",
    "describe_bound_excess",
    "explain_infeasible",
    "find_axis_problem",
    "worst_bound_excess",
]

#: Largest accepted excess of the re-simulated ZMP over the shrunk bounds [m]: 1 um, far below
#: any physical effect (the margin is 1 cm) but above the polished solution's ~1e-10 m, so it
#: only catches a solver that did not converge.
ZMP_BOUND_TOLERANCE_M = 1e-6
#: Largest accepted end-state error of the re-simulated COG, for x [m], x' [m/s] and x''
#: [m/s^2]: 10 um / 10 um/s / 10 um/s^2 is at rest on target for any practical purpose.
TERMINAL_TOLERANCE = 1e-5


class CogPlanInfeasible(InfeasiblePlan):
    """No COG plan keeps the ZMP inside the shrunk support region, and where.

    axis: 0 (x) or 1 (y); time_s: when the problem is worst or starts [s] (None if unknown);
    bound_m: the shrunk bound crossed there [m]; value_m: the ZMP there (the reference, or
    the plan without the bounds) [m]. The message is the solver's view (``detail`` too).
    """

    def __init__(self, message: str, *, axis: int, time_s: float | None = None,
                 bound_m: float | None = None, value_m: float | None = None) -> None:
        super().__init__(message, detail=message)
        self.axis = axis
        self.time_s = time_s
        self.bound_m = bound_m
        self.value_m = value_m


def worst_bound_excess(zmp: np.ndarray, lo: np.ndarray, hi: np.ndarray
                       ) -> tuple[int, str, float, float]:
    """(sample, "upper"/"lower", bound [m], excess [m]) where the 1-D ZMP trajectory ``zmp``
    [m] leaves [``lo``, ``hi``] the most (excess <= 0: it stays inside, by -excess)."""
    above, below = zmp - hi, lo - zmp
    k = int(np.argmax(np.maximum(above, below)))
    if above[k] >= below[k]:
        return k, "upper", float(hi[k]), float(above[k])
    return k, "lower", float(lo[k]), float(below[k])


def compute_plan_zmp(trajectory: CartTableTrajectory, z_profile_m: np.ndarray | None
                     ) -> np.ndarray:
    """The ZMP (n, n_axes) [m] of a re-simulated plan, with the COG-height profile
    ``z_profile_m`` (n,) [m] if any (else the cart-table's own, at its constant height)."""
    if z_profile_m is None:
        return trajectory.zmp_m
    return trajectory.com_m - (z_profile_m / GRAVITY_M_S2)[:, None] * trajectory.com_acc_m_s2


def check_targets(ref: np.ndarray, lo: np.ndarray, hi: np.ndarray, margin_m: float,
                  dt_s: float) -> None:
    """Empty shrunk regions and start/end targets outside them are infeasible by physics:
    raise ``InfeasiblePlan`` saying where. ``ref``, ``lo``, ``hi``: (n, n_axes) [m]."""
    empty = np.argwhere(lo > hi)
    if empty.size:
        k, a = empty[0]
        raise CogPlanInfeasible(
            f"axis {a}: the support region shrunk by margin_m = {margin_m} m is empty at "
            f"t = {k * dt_s:.3f} s (sample {k}): {lo[k, a]:+.4f} > {hi[k, a]:+.4f} m",
            axis=int(a), time_s=k * dt_s, bound_m=float(lo[k, a]))
    for k, when in ((0, "start"), (ref.shape[0] - 1, "end")):
        for a in range(ref.shape[1]):
            if not lo[k, a] <= ref[k, a] <= hi[k, a]:
                bound = lo[k, a] if ref[k, a] < lo[k, a] else hi[k, a]
                raise CogPlanInfeasible(
                    f"axis {a}: the COG must {when} at rest over zmp_ref_m[{k}] = "
                    f"{ref[k, a]:+.4f} m, outside the shrunk region [{lo[k, a]:+.4f}, "
                    f"{hi[k, a]:+.4f}] m at t = {k * dt_s:.3f} s",
                    axis=a, time_s=k * dt_s, bound_m=float(bound), value_m=float(ref[k, a]))


def find_axis_problem(
    model: CartTable, z_profile_m: np.ndarray | None, ref: np.ndarray, lo: np.ndarray,
    hi: np.ndarray, jerk: np.ndarray
) -> str | None:
    """What is wrong with the re-simulated jerk (n,) [m/s^3] of one axis (its reference and
    shrunk bounds (n,) [m]), or None."""
    sim = simulate_cart_table(model, jerk[:, None], np.array([[ref[0]], [0.0], [0.0]]))
    zmp = compute_plan_zmp(sim, z_profile_m)[:, 0]
    if np.max(np.maximum(zmp - hi, lo - zmp)) > ZMP_BOUND_TOLERANCE_M:
        text = describe_bound_excess(zmp, lo, hi, model.dt_s, "the re-simulated plan")
        return f"{text} (tolerance {ZMP_BOUND_TOLERANCE_M:g} m)"
    end = np.array(
        [sim.com_m[-1, 0] - ref[-1], sim.com_vel_m_s[-1, 0], sim.com_acc_m_s2[-1, 0]]
    )
    if np.max(np.abs(end)) > TERMINAL_TOLERANCE:
        i = int(np.argmax(np.abs(end)))
        what = ("COG - final ZMP target [m]", "COG velocity [m/s]", "COG acceleration [m/s^2]")
        t_end = (ref.shape[0] - 1) * model.dt_s
        return (
            f"the re-simulated plan does not end at rest on target: {what[i]} = {end[i]:+.3e} "
            f"at t = {t_end:.3f} s (tolerance {TERMINAL_TOLERANCE:g})"
        )
    return None


def explain_infeasible(
    result: Any, n_eq: int, free_zmp: np.ndarray, lo: np.ndarray, hi: np.ndarray, dt_s: float,
    axis: int
) -> InfeasiblePlan:
    """The error for an OSQP infeasibility report (``result``, whose constraint rows after the
    first ``n_eq`` equalities are the ZMP bounds): the certificate's time span, and where and
    by how much the plan without the bounds (``free_zmp`` (n,) [m], the warm start's) crosses
    them."""
    cert = np.abs(np.asarray(result.prim_inf_cert)[n_eq:])
    involved = np.flatnonzero(cert > 1e-3 * cert.max())
    span = ""
    if involved.size:
        span = (
            f" OSQP's certificate involves the ZMP bounds over t = "
            f"{involved[0] * dt_s:.3f}..{involved[-1] * dt_s:.3f} s."
        )
    free = describe_bound_excess(free_zmp, lo, hi, dt_s, "Without the bounds, the best plan")
    k, _, bound, excess = worst_bound_excess(free_zmp, lo, hi)
    if excess <= 0.0 and involved.size:
        k = int(involved[0])
    return CogPlanInfeasible(
        f"axis {axis}: no COG trajectory keeps the ZMP inside the shrunk support region "
        f"(OSQP: {result.info.status}).{span} {free}",
        axis=axis, time_s=k * dt_s, bound_m=bound if excess > 0.0 else None,
        value_m=float(free_zmp[k]) if excess > 0.0 else None)


def describe_bound_excess(zmp: np.ndarray, lo: np.ndarray, hi: np.ndarray, dt: float,
                          who: str) -> str:
    """Where and by how much a 1-D ZMP trajectory [m] leaves [lo, hi] the most (``who``: the
    sentence's subject; ``dt``: sample time [s])."""
    k, side, bound, excess = worst_bound_excess(zmp, lo, hi)
    if excess <= 0.0:
        return f"{who} stays inside the bounds (closest: {-excess:.3e} m at t = {k * dt:.3f} s)"
    return (
        f"{who} crosses the {side} bound {bound:+.4f} m by {excess:.3e} m at t = {k * dt:.3f} s "
        f"(sample {k}, ZMP {zmp[k]:+.4f} m)"
    )
