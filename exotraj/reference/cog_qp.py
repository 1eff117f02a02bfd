"""Whole-trajectory bounded COG reference: one sparse QP over the cart-table, solved by OSQP.

Per axis, over the whole trajectory t_k = k dt, k = 0..n-1,

    minimise   sum_k (p_k - p_ref,k)^2  +  w sum_k v_k^2          [m^2], w in [s^6]
    subject to the cart-table dynamics (exact zero-order hold, ``CartTable``),
               lower_k + margin <= p_k <= upper_k - margin   at every sample (hard),
               s_0 = [p_ref,0, 0, 0]       (COG at rest over the first ZMP target),
               s_n-1 = [p_ref,n-1, 0, 0]   (at rest over the last one: x' = x'' = 0, so the
                                            capture point x + x'/omega = x = p ends on target).

Formulation, chosen for solve speed (measured by ``benchmarks/bench_cog.py``):

- Sparse, not fully condensed: the condensed form (jerk only) has a dense lower-triangular ZMP
  map, i.e. a dense n x n P and dense bound rows, and OSQP's factorization would be O(n^3). The
  fully sparse form (state and jerk of every sample as variables, 4n of them) is banded but
  large. ``condensing_samples`` (default 8) partially condenses it: the variables are the state
  at the start of each block of samples and the jerk of every sample, and the states inside a
  block are eliminated with the lifted matrices (``lift_cart_table``). That is n + 3n/8 instead
  of 4n variables with still-banded KKT matrices: with the warm start below, each solve is about
  2x faster than the fully sparse form (1) for the same optimum. The problem is unchanged (one
  jerk per sample, bounds and cost at every sample). The matrices are assembled directly in
  numpy/scipy.sparse: CasADi would only add a graph build for a few small repeated blocks.
- Warm start from the equality-constrained optimum: the QP without the ZMP bounds is one
  linear (KKT) solve, factorized once at build time. Its primal and dual solution is passed to
  OSQP as the warm start of every solve: where the bounds are inactive it already is the optimum
  and OSQP stops at its first termination check (checked every 5 iterations, not 25); where
  they are active OSQP only has to find the active set. The warm start depends only on the
  reference, so results do not depend on what the problem solved before.
- OSQP settings: eps_abs = eps_rel = 1e-5 with solution polishing (OSQP's defaults, 1e-3 and no
  polish, report "solved" with millimetre ZMP errors once re-simulated). If polishing fails
  (e.g. degenerate active sets), the solve is repeated, warm, at eps = 1e-7.

Every result is scored by re-simulating its jerk through the cart-table from the fixed initial
state (``simulate_cart_table``), never by the solver's own states; a plan whose re-simulated ZMP
leaves the shrunk bounds by more than ``ZMP_BOUND_TOLERANCE_M``, or whose end state misses
rest on target by more than ``TERMINAL_TOLERANCE``, raises ``InfeasiblePlan``, as does an OSQP
infeasibility report (with the time, bound and amount where the unbounded plan crosses it).

Build once per (n_samples, dt, z_c, weights, condensing) with ``build_cog_qp`` and call
``CogQP.solve`` for each reference: a solve only updates OSQP's vectors (q, l, u).
"""

from __future__ import annotations

import time
from collections.abc import Mapping

import numpy as np
import osqp
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from exotraj.errors import InfeasiblePlan, PatientError
from exotraj.reference.cart_table import (
    CartTable,
    _check_positive,
    lift_cart_table,
    simulate_cart_table,
)
from exotraj.reference.cog_reference import CogReference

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
#: Default jerk weight w [s^6]: with it the ZMP tracks smooth references to about 0.1 mm.
DEFAULT_JERK_WEIGHT_S6 = 1e-6
#: Default number of samples per condensed block (see the module docstring).
DEFAULT_CONDENSING_SAMPLES = 8
#: Largest accepted excess of the re-simulated ZMP over the shrunk bounds [m]: 1 um, far below
#: any physical effect (the margin is 1 cm) but above the polished solution's ~1e-10 m, so it
#: only catches a solver that did not converge.
ZMP_BOUND_TOLERANCE_M = 1e-6
#: Largest accepted end-state error of the re-simulated COG, for x [m], x' [m/s] and x''
#: [m/s^2]: 10 um / 10 um/s / 10 um/s^2 is at rest on target for any practical purpose.
TERMINAL_TOLERANCE = 1e-5

_OSQP_DEFAULTS: dict[str, object] = {
    "eps_abs": 1e-5,
    "eps_rel": 1e-5,
    "polishing": True,
    "warm_starting": True,
    "check_termination": 5,
    "max_iter": 20000,
    "verbose": False,
}
_REFINE_EPS = 1e-7
_SOLVED = {osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE}
_INFEASIBLE = {
    osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE,
    osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE,
}


def _assemble(model: CartTable, n: int, weight: float, block: int) -> dict[str, object]:
    """QP matrices; variables [s_0, v_0..v_{L-1}, s_1, v_L.., ..., s_B] (s_j: block states)."""
    n_blocks = -(-(n - 1) // block)
    lengths = np.full(n_blocks, block)
    lengths[-1] = (n - 1) - (n_blocks - 1) * block
    starts = np.concatenate([[0], np.cumsum(3 + lengths)])
    n_var = int(starts[-1]) + 3
    C = model.C[0]
    z_rows, z_cols, z_vals, d_rows, d_cols, d_vals = ([] for _ in range(6))
    for length in np.unique(lengths):
        L = int(length)
        blocks = np.flatnonzero(lengths == L)
        Phi, Gamma = lift_cart_table(model, L)
        # ZMP at the L samples of a block, from its start state and its jerks.
        Z = np.hstack([Phi[:L].transpose(0, 2, 1) @ C, Gamma[:L].transpose(0, 2, 1) @ C])
        # Block dynamics: -Phi[L] s_j - Gamma[L] v + s_{j+1} = 0 (s_{j+1} at column 3 + L).
        D = np.hstack([-Phi[L], -Gamma[L], np.eye(3)])
        for M, rows, cols, vals, row0 in (
            (Z, z_rows, z_cols, z_vals, blocks * block),
            (D, d_rows, d_cols, d_vals, 3 * blocks),
        ):
            r, c = np.nonzero(M)
            rows.append((row0[:, None] + r).ravel())
            cols.append((starts[blocks][:, None] + c).ravel())
            vals.append(np.tile(M[r, c], len(blocks)))
    z_rows.append(np.full(3, n - 1))  # the last sample is the final block state
    z_cols.append(starts[-1] + np.arange(3))
    z_vals.append(C)
    E = sp.csc_matrix(
        (np.concatenate(z_vals), (np.concatenate(z_rows), np.concatenate(z_cols))),
        shape=(n, n_var),
    )
    E.eliminate_zeros()
    D = sp.csc_matrix(
        (np.concatenate(d_vals), (np.concatenate(d_rows), np.concatenate(d_cols))),
        shape=(3 * n_blocks, n_var),
    )
    ends = np.concatenate([np.arange(3), starts[-1] + np.arange(3)])
    Bnd = sp.csc_matrix((np.ones(6), (np.arange(6), ends)), shape=(6, n_var))
    jerk_index = np.concatenate(
        [s + 3 + np.arange(L) for s, L in zip(starts[:-1], lengths, strict=True)]
    )
    jerk_weight = np.zeros(n_var)
    jerk_weight[jerk_index] = 2.0 * weight
    P = (2.0 * (E.T @ E) + sp.diags(jerk_weight)).tocsc()
    A_eq = sp.vstack([D, Bnd], format="csc")
    return {
        "E": E,
        "E_T": E.T.tocsr(),
        "P": P,
        "A_eq": A_eq,
        "A": sp.vstack([A_eq, E], format="csc"),
        "jerk_index": jerk_index,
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
    )

    def __init__(
        self,
        model: CartTable,
        n_samples: int,
        jerk_weight_s6: float,
        condensing_samples: int,
        margin_m: float,
        solver_options: Mapping[str, object] | None,
    ) -> None:
        start = time.perf_counter()
        self.model = model
        self.n_samples = n_samples
        self.jerk_weight_s6 = jerk_weight_s6
        self.condensing_samples = condensing_samples
        self.margin_m = margin_m
        m = _assemble(model, n_samples, jerk_weight_s6, condensing_samples)
        self._E, self._E_T, self._jerk_index = m["E"], m["E_T"], m["jerk_index"]
        self._n_var = m["P"].shape[0]
        self._n_eq = m["A_eq"].shape[0]
        kkt = sp.bmat([[m["P"], m["A_eq"].T], [m["A_eq"], None]], format="csc")
        self._kkt = spla.splu(kkt)
        settings = dict(_OSQP_DEFAULTS)
        settings.update(solver_options or {})
        self._solver = osqp.OSQP()
        n_con = m["A"].shape[0]
        try:
            self._solver.setup(
                sp.triu(m["P"], format="csc"),
                np.zeros(self._n_var),
                m["A"],
                np.zeros(n_con),
                np.zeros(n_con),
                **settings,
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
    ) -> CogReference:
        """Plan the COG for one ZMP reference inside a support region.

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
        lower = _broadcast(lower_m, "lower_m", ref.shape)
        upper = _broadcast(upper_m, "upper_m", ref.shape)
        bad = np.argwhere(lower > upper)
        if bad.size:
            k, a = bad[0]
            raise PatientError(
                "lower_m",
                f"{lower[k, a]} > upper_m = {upper[k, a]} at sample {k}, axis {a}",
                "lower_m <= upper_m",
            )
        lo, hi = lower + self.margin_m, upper - self.margin_m
        self._check_targets(ref, lo, hi)
        statuses = []
        jerk = np.zeros(ref.shape)  # the last sample's jerk acts after the end: 0 keeps rest
        for axis in range(ref.shape[1]):
            x, status = self._solve_axis(ref[:, axis], lo[:, axis], hi[:, axis], axis)
            jerk[:-1, axis] = x[self._jerk_index]
            statuses.append(status)
        state0 = np.stack([ref[0], np.zeros(ref.shape[1]), np.zeros(ref.shape[1])])
        sim = simulate_cart_table(self.model, jerk, state0)
        self._score(sim.zmp_m, lo, hi, "the re-simulated plan (OSQP reported solved)")
        end = np.stack([sim.com_m[-1] - ref[-1], sim.com_vel_m_s[-1], sim.com_acc_m_s2[-1]])
        if np.max(np.abs(end)) > TERMINAL_TOLERANCE:
            i, a = np.unravel_index(np.argmax(np.abs(end)), end.shape)
            what = ("COG - final ZMP target [m]", "COG velocity [m/s]", "COG acceleration [m/s^2]")
            raise InfeasiblePlan(
                f"axis {a}: the re-simulated plan does not end at rest on target: {what[i]} = "
                f"{end[i, a]:+.3e} at t = {(n - 1) * self.dt_s:.3f} s (tolerance "
                f"{TERMINAL_TOLERANCE:g}); OSQP status {statuses[a]}"
            )
        return CogReference(
            time_s=np.arange(n) * self.dt_s,
            com_m=sim.com_m,
            com_vel_m_s=sim.com_vel_m_s,
            com_acc_m_s2=sim.com_acc_m_s2,
            zmp_m=sim.zmp_m,
            zmp_ref_m=ref,
            jerk_m_s3=jerk,
            zmp_lower_m=lo,
            zmp_upper_m=hi,
            method="bounded_qp",
            solver_status=tuple(statuses),
            solve_time_s=time.perf_counter() - start,
        )

    def _check_targets(self, ref: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        """Empty shrunk regions and start/end targets outside them are infeasible by physics."""
        empty = np.argwhere(lo > hi)
        if empty.size:
            k, a = empty[0]
            raise InfeasiblePlan(
                f"axis {a}: the support region shrunk by margin_m = {self.margin_m} m is empty at "
                f"t = {k * self.dt_s:.3f} s (sample {k}): {lo[k, a]:+.4f} > {hi[k, a]:+.4f} m"
            )
        for k, when in ((0, "start"), (self.n_samples - 1, "end")):
            for a in range(ref.shape[1]):
                if not lo[k, a] <= ref[k, a] <= hi[k, a]:
                    raise InfeasiblePlan(
                        f"axis {a}: the COG must {when} at rest over zmp_ref_m[{k}] = "
                        f"{ref[k, a]:+.4f} m, outside the shrunk region [{lo[k, a]:+.4f}, "
                        f"{hi[k, a]:+.4f}] m at t = {k * self.dt_s:.3f} s"
                    )

    def _solve_axis(
        self, ref: np.ndarray, lo: np.ndarray, hi: np.ndarray, axis: int
    ) -> tuple[np.ndarray, str]:
        q = -2.0 * (self._E_T @ ref)
        b_eq = np.zeros(self._n_eq)
        b_eq[-6:] = [ref[0], 0.0, 0.0, ref[-1], 0.0, 0.0]
        kkt_solution = self._kkt.solve(np.concatenate([-q, b_eq]))
        x_eq = kkt_solution[: self._n_var]
        y_warm = np.concatenate([kkt_solution[self._n_var :], np.zeros(self.n_samples)])
        solver = self._solver
        solver.update(q=q, l=np.concatenate([b_eq, lo]), u=np.concatenate([b_eq, hi]))
        solver.warm_start(x=x_eq, y=y_warm)
        result = solver.solve(raise_error=False)
        if result.info.status_val in _INFEASIBLE:
            self._raise_infeasible(ref, lo, hi, x_eq, result, axis)
        if (
            result.info.status_val != osqp.SolverStatus.OSQP_SOLVED
            or result.info.status_polish != 1
        ):
            eps = {k: getattr(solver.settings, k) for k in ("eps_abs", "eps_rel")}
            solver.update_settings(eps_abs=_REFINE_EPS, eps_rel=_REFINE_EPS)
            result = solver.solve(raise_error=False)
            solver.update_settings(**eps)
            if result.info.status_val in _INFEASIBLE:
                self._raise_infeasible(ref, lo, hi, x_eq, result, axis)
        if result.info.status_val not in _SOLVED:
            raise InfeasiblePlan(
                f"axis {axis}: OSQP did not solve the COG plan: status '{result.info.status}' "
                f"after {result.info.iter} iterations"
            )
        status = result.info.status + (" (polished)" if result.info.status_polish == 1 else "")
        return np.array(result.x), status

    def _raise_infeasible(
        self,
        ref: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        x_eq: np.ndarray,
        result: object,
        axis: int,
    ) -> None:
        zmp_free = self._E @ x_eq
        cert = np.abs(np.asarray(result.prim_inf_cert)[self._n_eq :])
        involved = np.flatnonzero(cert > 1e-3 * cert.max()) if cert.max() > 0 else []
        span = ""
        if len(involved):
            span = (
                f" OSQP's certificate involves the ZMP bounds over t = "
                f"{involved[0] * self.dt_s:.3f}..{involved[-1] * self.dt_s:.3f} s."
            )
        raise InfeasiblePlan(
            f"axis {axis}: no COG trajectory keeps the ZMP inside the shrunk support region "
            f"(OSQP: {result.info.status}).{span} "
            + _excess_text(
                zmp_free, lo, hi, self.dt_s, "Without the bounds, the best-tracking plan"
            )
        )

    def _score(self, zmp: np.ndarray, lo: np.ndarray, hi: np.ndarray, who: str) -> None:
        excess = np.maximum(zmp - hi, lo - zmp)
        if np.max(excess) > ZMP_BOUND_TOLERANCE_M:
            k, a = np.unravel_index(np.argmax(excess), excess.shape)
            raise InfeasiblePlan(
                f"axis {a}: "
                + _excess_text(zmp[:, a], lo[:, a], hi[:, a], self.dt_s, who)
                + f" (tolerance {ZMP_BOUND_TOLERANCE_M:g} m)"
            )


def _excess_text(zmp: np.ndarray, lo: np.ndarray, hi: np.ndarray, dt: float, who: str) -> str:
    """Where and by how much a 1-D ZMP trajectory leaves [lo, hi] the most."""
    above, below = zmp - hi, lo - zmp
    k = int(np.argmax(np.maximum(above, below)))
    side, bound, excess = (
        ("upper", hi[k], above[k]) if above[k] >= below[k] else ("lower", lo[k], below[k])
    )
    return (
        f"{who} crosses the {side} bound {bound:+.4f} m by {excess:.3e} m at t = {k * dt:.3f} s "
        f"(sample {k}, ZMP {zmp[k]:+.4f} m)"
    )


def _broadcast(value: object, name: str, shape: tuple[int, int]) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.array(value, dtype=float), shape)
    except ValueError as err:
        raise PatientError(name, np.shape(value), f"a float or an array of shape {shape}") from err
    if np.any(np.isnan(arr)):
        raise PatientError(name, "NaN", "numbers (+-inf for no bound)")
    return arr


def build_cog_qp(
    n_samples: int,
    dt_s: float,
    z_c_m: float,
    *,
    jerk_weight_s6: float = DEFAULT_JERK_WEIGHT_S6,
    condensing_samples: int = DEFAULT_CONDENSING_SAMPLES,
    margin_m: float = DEFAULT_MARGIN_M,
    solver_options: Mapping[str, object] | None = None,
) -> CogQP:
    """Build (assemble, factorize, set up OSQP) the bounded COG QP for one trajectory structure.

    Args:
        n_samples: number of samples n of every reference it will solve (t_k = k dt), >= 4.
        dt_s: sample time [s].
        z_c_m: COG height of the cart-table [m].
        jerk_weight_s6: weight w of the squared jerk [s^6] per sample, > 0.
        condensing_samples: samples per condensed block (1 = fully sparse); changes the speed
            of a solve, not its optimum.
        margin_m: shrink of the support region on each side [m], >= 0.
        solver_options: OSQP settings overriding the defaults, passed through unchanged.
    """
    model = CartTable(z_c_m=z_c_m, dt_s=dt_s)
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
    )
