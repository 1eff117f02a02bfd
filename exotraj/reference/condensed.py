"""The partially condensed cart-table matrices of the whole-trajectory COG QP (``cog_qp``).

The variables are the cart-table state at the start of each block of ``block`` samples and the
jerk of every sample; the states inside a block are eliminated with ``lift_cart_table``. This
module maps those variables to the ZMP of every sample (E), the cost (P), and the equality rows
(block dynamics, rest at both ends, waypoints); ``cog_qp`` adds the bounds and the solver.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from exotraj.model.linear_plant import GRAVITY_M_S2
from exotraj.reference.cart_table import CartTable, lift_cart_table

__all__ = ["assemble_condensed"]


def assemble_condensed(
    model: CartTable,
    n: int,
    weight: float,
    block: int,
    waypoints: tuple[int, ...] = (),
    z_profile_m: np.ndarray | None = None,
) -> tuple[sp.csc_matrix, sp.csc_matrix, sp.csc_matrix, np.ndarray]:
    """ZMP map E, cost P, equality rows A_eq and the jerk columns, for the variables
    [s_0, v_0..v_{L-1}, s_1, v_L.., ..., s_B] (s_j: the state at the start of block j).
    A_eq: block dynamics, start and end at rest, then the COG at each waypoint sample.
    With ``z_profile_m`` (n,), the ZMP of sample k is x_k - z_k / g x''_k (a COG height that
    changes along the motion: the dynamics are a triple integrator whatever z_c is)."""
    n_blocks = -(-(n - 1) // block)
    lengths = np.full(n_blocks, block)
    lengths[-1] = (n - 1) - (n_blocks - 1) * block
    starts = np.concatenate([[0], np.cumsum(3 + lengths)])
    n_var = int(starts[-1]) + 3
    C = model.C[0]
    e0 = np.array([1.0, 0.0, 0.0])  # picks the COG position out of a state
    e2 = np.array([0.0, 0.0, 1.0])  # picks its acceleration
    a_rows: list[np.ndarray] = []
    a_cols: list[np.ndarray] = []
    a_vals: list[np.ndarray] = []
    x_rows: list[np.ndarray] = []
    x_cols: list[np.ndarray] = []
    x_vals: list[np.ndarray] = []
    z_rows: list[np.ndarray] = []
    z_cols: list[np.ndarray] = []
    z_vals: list[np.ndarray] = []
    d_rows: list[np.ndarray] = []
    d_cols: list[np.ndarray] = []
    d_vals: list[np.ndarray] = []
    for length in np.unique(lengths):
        L = int(length)
        blocks = np.flatnonzero(lengths == L)
        Phi, Gamma = lift_cart_table(model, L)
        # ZMP at the L samples of a block, from its start state and its jerks.
        Z = np.hstack([Phi[:L].transpose(0, 2, 1) @ C, Gamma[:L].transpose(0, 2, 1) @ C])
        X = np.hstack([Phi[:L].transpose(0, 2, 1) @ e0, Gamma[:L].transpose(0, 2, 1) @ e0])
        Acc = np.hstack([Phi[:L].transpose(0, 2, 1) @ e2, Gamma[:L].transpose(0, 2, 1) @ e2])
        # Block dynamics: -Phi[L] s_j - Gamma[L] v + s_{j+1} = 0 (s_{j+1} at column 3 + L).
        D = np.hstack([-Phi[L], -Gamma[L], np.eye(3)])
        for M, rows, cols, vals, row0 in (
            (Z, z_rows, z_cols, z_vals, blocks * block),
            (X, x_rows, x_cols, x_vals, blocks * block),
            (Acc, a_rows, a_cols, a_vals, blocks * block),
            (D, d_rows, d_cols, d_vals, 3 * blocks),
        ):
            r, c = np.nonzero(M)
            rows.append((row0[:, None] + r).ravel())
            cols.append((starts[blocks][:, None] + c).ravel())
            vals.append(np.tile(M[r, c], len(blocks)))
    z_rows.append(np.full(3, n - 1))  # the last sample is the final block state
    z_cols.append(starts[-1] + np.arange(3))
    z_vals.append(C)
    x_rows.append(np.full(3, n - 1))
    x_cols.append(starts[-1] + np.arange(3))
    x_vals.append(e0)
    a_rows.append(np.full(3, n - 1))
    a_cols.append(starts[-1] + np.arange(3))
    a_vals.append(e2)
    X = sp.csr_matrix(
        (np.concatenate(x_vals), (np.concatenate(x_rows), np.concatenate(x_cols))),
        shape=(n, n_var),
    )
    E = sp.csc_matrix(
        (np.concatenate(z_vals), (np.concatenate(z_rows), np.concatenate(z_cols))),
        shape=(n, n_var),
    )
    if z_profile_m is not None:
        Acc_map = sp.csr_matrix(
            (np.concatenate(a_vals), (np.concatenate(a_rows), np.concatenate(a_cols))),
            shape=(n, n_var),
        )
        E = (X - sp.diags(np.asarray(z_profile_m) / GRAVITY_M_S2) @ Acc_map).tocsc()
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
    W = X[np.asarray(waypoints, dtype=int)]  # COG through given positions at these samples
    return E, P, sp.vstack([D, Bnd, W], format="csc"), jerk_index
