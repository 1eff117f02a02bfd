"""The partially condensed cart-table matrices of the whole-trajectory COG QP (``cog_qp``).

The variables are the cart-table state at the start of each block of ``block`` samples and the
jerk of every sample; the states inside a block are eliminated with ``lift_cart_table``. This
module maps those variables to the ZMP of every sample (E), the cost (P), and the equality rows
(block dynamics, rest at both ends, waypoints, rest points); ``cog_qp`` adds the bounds and
the solver.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from exotraj.model.linear_plant import GRAVITY_M_S2
from exotraj.reference.cart_table import CartTable, lift_cart_table

__all__ = ["assemble_condensed"]


#: Picks the COG position (``_E0``), velocity (``_E1``) and acceleration (``_E2``) out of a
#: cart-table state.
_E0 = np.array([1.0, 0.0, 0.0])
_E1 = np.array([0.0, 1.0, 0.0])
_E2 = np.array([0.0, 0.0, 1.0])


class _Triplets:
    """(row, column, value) arrays of one sparse matrix, collected block length by block
    length."""

    def __init__(self) -> None:
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.vals: list[np.ndarray] = []

    def add(self, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray) -> None:
        self.rows.append(rows)
        self.cols.append(cols)
        self.vals.append(vals)

    def coo(self) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        return (np.concatenate(self.vals),
                (np.concatenate(self.rows), np.concatenate(self.cols)))


def _block_layout(n: int, block: int) -> tuple[np.ndarray, np.ndarray, int]:
    """(samples per block, first column of each block's variables, number of variables)."""
    n_blocks = -(-(n - 1) // block)
    lengths = np.full(n_blocks, block)
    lengths[-1] = (n - 1) - (n_blocks - 1) * block
    starts = np.concatenate([[0], np.cumsum(3 + lengths)])
    return lengths, starts, int(starts[-1]) + 3


def _block_triplets(model: CartTable, n: int, block: int, lengths: np.ndarray,
                    starts: np.ndarray) -> dict[str, _Triplets]:
    """The triplets of the ZMP ("zmp"), COG ("cog"), COG velocity ("vel") and acceleration
    ("acc") of every sample and of the block dynamics ("dynamics"), one lifted model per
    block length."""
    C = model.C[0]
    out = {key: _Triplets() for key in ("acc", "vel", "cog", "zmp", "dynamics")}
    for length in np.unique(lengths):
        L = int(length)
        blocks = np.flatnonzero(lengths == L)
        Phi, Gamma = lift_cart_table(model, L)
        # ZMP at the L samples of a block, from its start state and its jerks.
        Z = np.hstack([Phi[:L].transpose(0, 2, 1) @ C, Gamma[:L].transpose(0, 2, 1) @ C])
        X = np.hstack([Phi[:L].transpose(0, 2, 1) @ _E0, Gamma[:L].transpose(0, 2, 1) @ _E0])
        Acc = np.hstack([Phi[:L].transpose(0, 2, 1) @ _E2, Gamma[:L].transpose(0, 2, 1) @ _E2])
        Vel = np.hstack([Phi[:L].transpose(0, 2, 1) @ _E1, Gamma[:L].transpose(0, 2, 1) @ _E1])
        # Block dynamics: -Phi[L] s_j - Gamma[L] v + s_{j+1} = 0 (s_{j+1} at column 3 + L).
        D = np.hstack([-Phi[L], -Gamma[L], np.eye(3)])
        for M, key, row0 in ((Z, "zmp", blocks * block), (X, "cog", blocks * block),
                             (Acc, "acc", blocks * block), (Vel, "vel", blocks * block),
                             (D, "dynamics", 3 * blocks)):
            r, c = np.nonzero(M)
            out[key].add((row0[:, None] + r).ravel(), (starts[blocks][:, None] + c).ravel(),
                         np.tile(M[r, c], len(blocks)))
    last_cols = starts[-1] + np.arange(3)  # the last sample is the final block state
    for key, row in (("zmp", C), ("cog", _E0), ("vel", _E1), ("acc", _E2)):
        out[key].add(np.full(3, n - 1), last_cols, row)
    return out


def _zmp_rows(triplets: dict[str, _Triplets], n: int, n_var: int,
              z_profile_m: np.ndarray | None) -> tuple[sp.csc_matrix, sp.csr_matrix]:
    """(E, X): the ZMP and the COG of every sample; with ``z_profile_m`` the ZMP is
    x_k - z_k / g x''_k."""
    X = sp.csr_matrix(triplets["cog"].coo(), shape=(n, n_var))
    E = sp.csc_matrix(triplets["zmp"].coo(), shape=(n, n_var))
    if z_profile_m is not None:
        Acc_map = sp.csr_matrix(triplets["acc"].coo(), shape=(n, n_var))
        E = (X - sp.diags(np.asarray(z_profile_m) / GRAVITY_M_S2) @ Acc_map).tocsc()
    E.eliminate_zeros()
    return E, X


def _jerk_weights(starts: np.ndarray, lengths: np.ndarray, n_var: int,
                  weight: float) -> tuple[np.ndarray, np.ndarray]:
    """(the jerk columns, the cost's diagonal: 2 x ``weight`` on them, 0 elsewhere)."""
    jerk_index = np.concatenate(
        [s + 3 + np.arange(L) for s, L in zip(starts[:-1], lengths, strict=True)]
    )
    jerk_weight = np.zeros(n_var)
    jerk_weight[jerk_index] = 2.0 * weight
    return jerk_index, jerk_weight


def assemble_condensed(
    model: CartTable,
    n: int,
    weight: float,
    block: int,
    waypoints: tuple[int, ...] = (),
    z_profile_m: np.ndarray | None = None,
    rests: tuple[int, ...] = (),
) -> tuple[sp.csc_matrix, sp.csc_matrix, sp.csc_matrix, np.ndarray]:
    """ZMP map E, cost P, equality rows A_eq and the jerk columns, for the variables
    [s_0, v_0..v_{L-1}, s_1, v_L.., ..., s_B] (s_j: the state at the start of block j).
    A_eq: block dynamics, start and end at rest, the COG at each waypoint sample, then the
    COG velocity and acceleration at each of the ``rests`` samples (with a waypoint there: at
    rest at a given position).
    With ``z_profile_m`` (n,), the ZMP of sample k is x_k - z_k / g x''_k (a COG height that
    changes along the motion: the dynamics are a triple integrator whatever z_c is)."""
    lengths, starts, n_var = _block_layout(n, block)
    triplets = _block_triplets(model, n, block, lengths, starts)
    E, X = _zmp_rows(triplets, n, n_var, z_profile_m)
    D = sp.csc_matrix(triplets["dynamics"].coo(), shape=(3 * len(lengths), n_var))
    ends = np.concatenate([np.arange(3), starts[-1] + np.arange(3)])
    Bnd = sp.csc_matrix((np.ones(6), (np.arange(6), ends)), shape=(6, n_var))
    jerk_index, jerk_weight = _jerk_weights(starts, lengths, n_var, weight)
    P = (2.0 * (E.T @ E) + sp.diags(jerk_weight)).tocsc()
    W = X[np.asarray(waypoints, dtype=int)]  # COG through given positions at these samples
    at = np.asarray(rests, dtype=int)
    V = sp.csr_matrix(triplets["vel"].coo(), shape=(n, n_var))[at]
    A = sp.csr_matrix(triplets["acc"].coo(), shape=(n, n_var))[at]
    return E, P, sp.vstack([D, Bnd, W, V, A], format="csc"), jerk_index
