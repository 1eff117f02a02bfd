"""Whole-trajectory bounded COG reference: one sparse QP over the cart-table, solved by OSQP.

Per axis, over the whole trajectory t_k = k dt, k = 0..n-1,

    minimise   sum_k (p_k - p_ref,k)^2  +  w sum_k v_k^2          [m^2], w in [s^6]
    subject to the cart-table dynamics (exact zero-order hold, ``CartTable``),
               lower_k + margin <= p_k <= upper_k - margin   at every sample (hard),
               s_0 = [p_ref,0, 0, 0]       (COG at rest over the first ZMP target),
               s_n-1 = [p_ref,n-1, 0, 0]   (at rest over the last one: x' = x'' = 0, so the
                                            capture point x + x'/omega = x = p ends on target).

Formulation, chosen for solve speed (measured by ``benchmarks/bench_cog.py``):

- Partially condensed sparse QP. Fully condensed (jerk only), P and the bound rows are dense
  n x n and OSQP's factorization is O(n^3); fully sparse (state and jerk of every sample, 4n
  variables) is banded but large. Here the variables are the state at the start of each block
  of ``condensing_samples`` (default 8) samples and the jerk of every sample, the states inside
  a block eliminated with ``lift_cart_table``: n + 3n/8 variables, still banded. A 10 s, 200 Hz
  solve takes ~2.4 ms instead of ~9.5 ms fully sparse, for the same optimum. The matrices are
  assembled in numpy/scipy.sparse (CasADi would only add a graph build for a few small blocks).
- Warm start from the equality-constrained optimum (one KKT solve, factorized at build time):
  where the bounds are inactive it is the optimum and OSQP stops at its first termination check
  (every 5 iterations, not 25); where they are active OSQP only has to find the active set. It
  depends only on the reference, so a result does not depend on what was solved before.
- eps_abs = eps_rel = 1e-5 with polishing (OSQP's defaults, 1e-3 without polish, report
  "solved" with millimetre ZMP errors once re-simulated). If polishing fails or the
  re-simulation misses, the solve is repeated once, warm, at eps = 1e-7 with more refinement.

Every result is scored by re-simulating its jerk through the cart-table from the fixed initial
state, never by the solver's states (``cog_qp_scoring``): a ZMP outside the shrunk bounds by
more than ``ZMP_BOUND_TOLERANCE_M``, an end state off rest on target by more than
``TERMINAL_TOLERANCE``, or an OSQP infeasibility report raise ``InfeasiblePlan`` saying where,
which bound, how much.
Build once per (n_samples, dt, z_c, weights) with ``build_cog_qp``; ``CogQP.solve`` then only
updates OSQP's vectors (q, l, u).
"""

from __future__ import annotations

import time
from collections.abc import Mapping

import numpy as np
import osqp
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from exotraj.errors import PatientError
from exotraj.reference.cart_table import (
    CartTable,
    _check_positive,
    simulate_cart_table,
)
from exotraj.reference.cog_qp_scoring import (
    TERMINAL_TOLERANCE,
    ZMP_BOUND_TOLERANCE_M,
    CogPlanInfeasible,
    check_targets,
    compute_plan_zmp,
    describe_bound_excess,
    explain_infeasible,
    find_axis_problem,
    worst_bound_excess,
)
from exotraj.reference.cog_reference import CogReference, broadcast_bounds
from exotraj.reference.condensed import assemble_condensed

__all__ = [
    "CogQP",
    "DEFAULT_CONDENSING_SAMPLES",
    "DEFAULT_JERK_WEIGHT_S6",
    "DEFAULT_MARGIN_M",
    "SAGITTAL_LOWER_M",
    "SAGITTAL_UPPER_M",
    "TERMINAL_TOLERANCE",
    "ZMP_BOUND_TOLERANCE_M",
    "build_cog_qp",
]

#: Sagittal support region along x, ankle at 0 ([0099]) [m].
SAGITTAL_LOWER_M = -0.05
SAGITTAL_UPPER_M = 0.25
#: Default shrink of the support region on each side [m]: room for the postural loop's
#: tracking error ([0105]) without touching the edge of the footplate.
DEFAULT_MARGIN_M = 0.01
#: Default jerk weight w [s^6]. Smooth references are tracked to ~0.1 mm for any w <= 1e-6;
#: 1e-8 also follows a 0.12 m ZMP step to ~4 mm (the preview: ~44 mm), at a peak jerk of
#: ~220 m/s^3 (the physics of a ZMP step: the COG acceleration must jump by g/z_c * 0.12).
DEFAULT_JERK_WEIGHT_S6 = 1e-8
#: Default number of samples per condensed block (see the module docstring).
DEFAULT_CONDENSING_SAMPLES = 8

_OSQP_DEFAULTS: dict[str, object] = {
    "eps_abs": 1e-5,
    "eps_rel": 1e-5,
    "polishing": True,
    "warm_starting": True,
    "check_termination": 5,
    "max_iter": 10000,
    "verbose": False,
}
#: Second attempt when polishing fails or the re-simulation misses: tighter ADMM tolerances and
#: more iterative refinement of the polished solution (whose equality residual can otherwise
#: drift to ~1e-5 m over 10 s when the ZMP rides a bound for a long time).
_REFINE_SETTINGS: dict[str, object] = {"eps_abs": 1e-7, "eps_rel": 1e-7, "polish_refine_iter": 30}
_SOLVED = {osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE}
_INFEASIBLE = {
    osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE,
    osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE,
}


class CogQP:
    """A built whole-trajectory COG QP (see the module docstring); create with ``build_cog_qp``.

    ``solve`` may be called any number of times with new references and bounds of the same
    length; it updates only OSQP's vectors and reuses the factorizations.
    """

    __slots__ = (
        "_E",
        "_E_T",
        "_jerk_index",
        "_kkt",
        "_n_eq",
        "_n_var",
        "_solver",
        "build_time_s",
        "condensing_samples",
        "jerk_weight_s6",
        "margin_m",
        "model",
        "n_samples",
        "rest_samples",
        "waypoint_samples",
        "z_profile_m",
    )

    def __init__(
        self,
        model: CartTable,
        n_samples: int,
        jerk_weight_s6: float,
        condensing_samples: int,
        margin_m: float,
        solver_options: Mapping[str, object] | None,
        waypoint_samples: tuple[int, ...] = (),
        z_profile_m: np.ndarray | None = None,
        rest_samples: tuple[int, ...] = (),
    ) -> None:
        start = time.perf_counter()
        self.z_profile_m = z_profile_m
        waypoints = tuple(sorted({int(k) for k in waypoint_samples}))
        if any(not 0 < k < n_samples - 1 for k in waypoints):
            raise PatientError("waypoint_samples", waypoints,
                               f"sample indices strictly between 0 and {n_samples - 1} (the "
                               "start and end are already fixed at rest)")
        self.waypoint_samples = waypoints
        self.rest_samples = tuple(sorted({int(k) for k in rest_samples}))
        if not set(self.rest_samples) <= set(waypoints):
            raise PatientError("rest_samples", self.rest_samples,
                               "some of waypoint_samples (a rest point has a position)")
        self.model = model
        self.n_samples = n_samples
        self.jerk_weight_s6 = jerk_weight_s6
        self.condensing_samples = condensing_samples
        self.margin_m = margin_m
        E, P, A_eq, self._jerk_index = assemble_condensed(
            model, n_samples, jerk_weight_s6, condensing_samples, waypoints, z_profile_m,
            self.rest_samples)
        self._E, self._E_T = E, E.T.tocsr()
        self._n_var, self._n_eq = P.shape[0], A_eq.shape[0]
        self._kkt = spla.splu(sp.bmat([[P, A_eq.T], [A_eq, None]], format="csc"))
        settings = {**_OSQP_DEFAULTS, **(solver_options or {})}
        self._solver = osqp.OSQP()
        A = sp.vstack([A_eq, E], format="csc")
        zeros = np.zeros(A.shape[0])
        try:
            self._solver.setup(
                sp.triu(P, format="csc"), np.zeros(self._n_var), A, zeros, zeros, **settings
            )
        except ValueError as err:
            raise PatientError("solver_options", dict(solver_options or {}), str(err)) from err
        self.build_time_s = time.perf_counter() - start

    @property
    def dt_s(self) -> float:
        """Sample time [s]."""
        return self.model.dt_s

    @property
    def z_c_m(self) -> float:
        """COG height [m]."""
        return self.model.z_c_m

    def solve(
        self,
        zmp_ref_m: np.ndarray,
        lower_m: float | np.ndarray = SAGITTAL_LOWER_M,
        upper_m: float | np.ndarray = SAGITTAL_UPPER_M,
        com_waypoints_m: np.ndarray | None = None,
    ) -> CogReference:
        """Plan the COG for one ZMP reference inside a support region.

        With ``waypoint_samples`` given at build time, ``com_waypoints_m``
        (n_waypoints, n_axes) [m] are the COG positions the plan must pass through there
        (e.g. the static COG of the posture keyframes).

        The hard ZMP bounds are ``lower_m + margin_m`` and ``upper_m - margin_m``; these shrunk
        bounds are recorded in the result.

        Args:
            zmp_ref_m: (n_samples, n_axes) ZMP reference [m].
            lower_m: lower edge of the support region [m], a float or (n_samples, n_axes)
                (default: the sagittal region's heel edge, -0.05 m).
            upper_m: upper edge [m], likewise (default: the sagittal toe edge, 0.25 m).

        Raises:
            PatientError: badly shaped arguments or lower_m > upper_m.
            InfeasiblePlan: no trajectory keeps the ZMP inside the shrunk region, or the
                re-simulated plan misses its bounds or terminal rest.
        """
        start = time.perf_counter()
        ref = np.array(zmp_ref_m, dtype=float)
        n = self.n_samples
        if ref.ndim != 2 or ref.shape[0] != n or ref.shape[1] < 1 or not np.all(np.isfinite(ref)):
            raise PatientError("zmp_ref_m", ref.shape, f"a finite array of shape ({n}, n_axes)")
        lower = broadcast_bounds(lower_m, "lower_m", ref.shape)
        upper = broadcast_bounds(upper_m, "upper_m", ref.shape)
        bad = np.argwhere(lower > upper)
        if bad.size:
            k, a = bad[0]
            raise PatientError(
                "lower_m",
                f"{lower[k, a]} > upper_m = {upper[k, a]} at sample {k}, axis {a}",
                "lower_m <= upper_m",
            )
        lo, hi = lower + self.margin_m, upper - self.margin_m
        check_targets(ref, lo, hi, self.margin_m, self.dt_s)
        statuses = []
        jerk = np.zeros(ref.shape)  # the last sample's jerk acts after the end: 0 keeps rest
        n_wp = len(self.waypoint_samples)
        wp = np.zeros((n_wp, ref.shape[1])) if com_waypoints_m is None else np.array(
            com_waypoints_m, dtype=float)
        if wp.shape != (n_wp, ref.shape[1]) or not np.all(np.isfinite(wp)):
            raise PatientError("com_waypoints_m", wp.shape,
                               f"a finite array of shape ({n_wp}, {ref.shape[1]})")
        for axis in range(ref.shape[1]):
            jerk[:, axis], status = self._solve_axis(ref[:, axis], lo[:, axis], hi[:, axis], axis,
                                                     wp[:, axis])
            statuses.append(status)
        state0 = np.stack([ref[0], np.zeros(ref.shape[1]), np.zeros(ref.shape[1])])
        sim = simulate_cart_table(self.model, jerk, state0)
        zmp = compute_plan_zmp(sim, self.z_profile_m)
        return CogReference(
            time_s=np.arange(n) * self.dt_s,
            com_m=sim.com_m,
            com_vel_m_s=sim.com_vel_m_s,
            com_acc_m_s2=sim.com_acc_m_s2,
            zmp_m=zmp,
            zmp_ref_m=ref,
            jerk_m_s3=jerk,
            zmp_lower_m=lo,
            zmp_upper_m=hi,
            method="bounded_qp",
            solver_status=tuple(statuses),
            solve_time_s=time.perf_counter() - start,
        )

    def _solve_axis(
        self, ref: np.ndarray, lo: np.ndarray, hi: np.ndarray, axis: int,
        waypoints: np.ndarray | None = None,
    ) -> tuple[np.ndarray, str]:
        """Jerk (n,) of one axis, accepted only once its re-simulation passes
        ``find_axis_problem``."""
        q = -2.0 * (self._E_T @ ref)
        b_eq = np.zeros(self._n_eq)
        n_wp = len(self.waypoint_samples)
        end = self._n_eq - 2 * len(self.rest_samples)  # then the rest rows: v = a = 0
        b_eq[end - n_wp - 6:end - n_wp] = [ref[0], 0.0, 0.0, ref[-1], 0.0, 0.0]
        if n_wp:
            b_eq[end - n_wp:end] = waypoints
        kkt_solution = self._kkt.solve(np.concatenate([-q, b_eq]))
        x_eq = kkt_solution[: self._n_var]
        solver = self._solver
        solver.update(q=q, l=np.concatenate([b_eq, lo]), u=np.concatenate([b_eq, hi]))
        solver.warm_start(
            x=x_eq, y=np.concatenate([kkt_solution[self._n_var :], np.zeros(self.n_samples)])
        )
        result = solver.solve(raise_error=False)
        for attempt in range(2):
            info = result.info
            if info.status_val == osqp.SolverStatus.OSQP_SIGINT:  # Ctrl-C: not infeasible
                raise KeyboardInterrupt
            if info.status_val in _INFEASIBLE:
                raise explain_infeasible(result, self._n_eq, self._E @ x_eq, lo, hi,
                                         self.dt_s, axis)
            problem = (
                f"OSQP did not solve the COG plan: status '{info.status}' after {info.iter} "
                "iterations. "
                + describe_bound_excess(self._E @ x_eq, lo, hi, self.dt_s,
                                        "Without the bounds, the plan")
            )
            if info.status_val in _SOLVED:
                jerk = np.zeros(self.n_samples)
                jerk[:-1] = result.x[self._jerk_index]
                found = find_axis_problem(self.model, self.z_profile_m, ref, lo, hi, jerk)
                polished = info.status_polish == 1
                if found is None and (polished or attempt == 1):
                    return jerk, info.status + (" (polished)" if polished else "")
                problem = found or f"polishing failed (OSQP status '{info.status}')"
            if attempt == 0:  # refine, warm from this iterate
                saved = {k: getattr(solver.settings, k) for k in _REFINE_SETTINGS}
                solver.update_settings(**_REFINE_SETTINGS)
                result = solver.solve(raise_error=False)
                solver.update_settings(**saved)
        free = self._E @ x_eq  # the plan without the bounds: where they bind the most
        k, _, bound, excess = worst_bound_excess(free, lo, hi)
        raise CogPlanInfeasible(f"axis {axis}: {problem}", axis=axis, time_s=k * self.dt_s,
                                bound_m=bound if excess > 0 else None,
                                value_m=float(free[k]) if excess > 0 else None)


def build_cog_qp(
    n_samples: int,
    dt_s: float,
    z_c_m: float | np.ndarray,
    *,
    jerk_weight_s6: float = DEFAULT_JERK_WEIGHT_S6,
    condensing_samples: int = DEFAULT_CONDENSING_SAMPLES,
    margin_m: float = DEFAULT_MARGIN_M,
    solver_options: Mapping[str, object] | None = None,
    waypoint_samples: tuple[int, ...] = (),
    rest_samples: tuple[int, ...] = (),
) -> CogQP:
    """Build (assemble, factorize, set up OSQP) the bounded COG QP for one trajectory structure.

    Args:
        n_samples: number of samples n of every reference it will solve (t_k = k dt), >= 4.
        dt_s: sample time [s].
        z_c_m: COG height of the cart-table [m], a constant or one per sample (n_samples,)
            (a posture change moves the COG up and down: sit-to-stand from ~0.6 to ~0.95 m).
        jerk_weight_s6: weight w of the squared jerk [s^6] per sample, > 0.
        condensing_samples: samples per condensed block (1 = fully sparse); changes the speed
            of a solve, not its optimum.
        margin_m: shrink of the support region on each side [m], >= 0.
        solver_options: OSQP settings overriding the defaults, passed through unchanged.
        waypoint_samples: samples (strictly inside the trajectory) where ``solve`` fixes the
            COG position (``com_waypoints_m``): a posture keyframe fixes the COG there.
        rest_samples: some of ``waypoint_samples`` where the COG is also at rest (zero velocity
            and acceleration): a hold, or a stop; at least 3 samples apart and from the ends.
    """
    profile = None
    if np.ndim(z_c_m) == 1:
        profile = np.array(z_c_m, dtype=float)
        if profile.shape != (n_samples,) or not np.all(np.isfinite(profile) & (profile > 0)):
            raise PatientError("z_c_m", f"array of shape {profile.shape}",
                               f"a COG height > 0 [m], or one per sample ({n_samples},)")
        profile.setflags(write=False)
    model = CartTable(z_c_m=float(np.mean(z_c_m)), dt_s=dt_s)
    _check_positive("jerk_weight_s6", jerk_weight_s6)
    for name, value, least in (
        ("n_samples", n_samples, 4),
        ("condensing_samples", condensing_samples, 1),
    ):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
            raise PatientError(name, value, f"an integer >= {least}")
    if margin_m != 0:
        _check_positive("margin_m", margin_m)
    return CogQP(
        model,
        int(n_samples),
        float(jerk_weight_s6),
        int(condensing_samples),
        float(margin_m),
        solver_options,
        tuple(waypoint_samples),
        profile,
        tuple(rest_samples),
    )
