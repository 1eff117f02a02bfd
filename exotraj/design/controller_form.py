"""The fixed controller structure of the NLP, and the warm start that fills it.

Structure: K(s) = D + sum_i C_i (s I - A_i)^-1 B_i, from y = [y_o, theta - theta_ref, theta']
(feedforward from the EMG and feedback from the joints, in one state-space controller) to u,
with ``n_blocks`` 2x2 real blocks

    A_i = [[sigma_i, w_s], [-q_i / w_s, sigma_i]],   poles sigma_i +- sqrt(-q_i),

so a block holds a complex pair (q_i > 0) or two real poles (q_i < 0); w_s = ``POLE_SCALE``
only scales the state. The order is 2 n_blocks. Its characteristic polynomial
s^2 + a1 s + a0 (a1 = -2 sigma, a0 = sigma^2 + q) has both roots in |s| <= R iff (Jury, with
s = R z) a0 <= R^2, R^2 + a1 R + a0 >= 0 and R^2 - a1 R + a0 >= 0: smooth constraints that keep
every controller pole slower than R.

The warm start reduces the full-order H-infinity controller: the modes faster than R are
residualized (their DC gain moves into D), then balanced truncation (python-control
``balred``) brings the rest to the order asked, and each 2x2 pair is brought to the form above
by a similarity transform.
"""

from __future__ import annotations

import control
import numpy as np
from scipy import linalg

from exotraj.errors import DesignError

__all__ = ["POLE_SCALE", "assemble", "block_form", "reduce_controller"]

#: State scale w_s of the 2x2 blocks [rad/s].
POLE_SCALE = 100.0
#: Poles closer than this (relative) are split apart before the block transform.
SPLIT_RTOL = 1e-6


def reduce_controller(a, b, c, d, order: int, pole_limit_rad_s: float
                      ) -> tuple[np.ndarray, ...]:
    """Residualize modes faster than ``pole_limit_rad_s``, then balanced-truncate to ``order``."""
    a, b, c, d = (np.asarray(m, dtype=float) for m in (a, b, c, d))
    t, u, n_slow = linalg.schur(a, output="real", sort=lambda x, y: np.hypot(x, y)
                                < pole_limit_rad_s)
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


def block_form(a, b, c, d, n_blocks: int) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                    np.ndarray, np.ndarray]:
    """(sigma, q, B, C, D) of the block structure, equivalent to (a, b, c, d).

    The controller is padded with zero-gain blocks (poles at -POLE_SCALE) if it has fewer than
    2 n_blocks states; an odd count of real poles is completed the same way.
    """
    a, b, c, d = (np.asarray(m, dtype=float) for m in (a, b, c, d))
    n = a.shape[0]
    if n > 2 * n_blocks:
        raise DesignError(f"controller of order {n} does not fit {n_blocks} 2x2 blocks")
    ev, vec = np.linalg.eig(a) if n else (np.zeros(0), np.zeros((0, 0)))
    w_inv = np.linalg.inv(vec) if n else vec
    bm, cm = w_inv @ b, c @ vec  # modal coordinates (complex)
    cplx = [i for i in range(n) if ev[i].imag > 0]
    real = sorted([i for i in range(n) if ev[i].imag == 0], key=lambda i: ev[i].real)
    pairs = [(i, int(np.argmin(np.abs(ev - np.conj(ev[i]))))) for i in cplx]
    pairs += [(real[k], real[k + 1]) for k in range(0, len(real) - 1, 2)]
    singles = [real[-1]] if len(real) % 2 else []
    sig, q = np.full(n_blocks, -POLE_SCALE), np.zeros(n_blocks)
    bb, cc = np.zeros((2 * n_blocks, b.shape[1])), np.zeros((c.shape[0], 2 * n_blocks))
    blk = 0
    for i, j in pairs:
        l1, l2 = ev[i], ev[j]
        if abs(l1 - l2) < SPLIT_RTOL * max(1.0, abs(l1)):
            l2 = l2 - SPLIT_RTOL * max(1.0, abs(l1))
        s_i = 0.5 * (l1 + l2).real
        delta2 = (0.5 * (l1 - l2)) ** 2  # = -q
        sig[blk], q[blk] = s_i, -delta2.real
        target = np.array([[s_i, POLE_SCALE], [-q[blk] / POLE_SCALE, s_i]])
        tev, tvec = np.linalg.eig(target)
        order = [int(np.argmin(np.abs(tev - lam))) for lam in (l1, l2)]
        tvec = tvec[:, order]
        # x_block = tvec z with z the modal states (i, j): B_blk = tvec Bm, C_blk = Cm tvec^-1.
        bb[2 * blk:2 * blk + 2] = (tvec @ bm[[i, j]]).real
        cc[:, 2 * blk:2 * blk + 2] = (cm[:, [i, j]] @ np.linalg.inv(tvec)).real
        blk += 1
    for i in singles:  # one real pole: pair it with a zero-gain pole at -POLE_SCALE
        l1, l2 = ev[i].real, -POLE_SCALE if abs(ev[i].real + POLE_SCALE) > 1 else -2 * POLE_SCALE
        s_i, half = 0.5 * (l1 + l2), 0.5 * (l1 - l2)
        sig[blk], q[blk] = s_i, -half**2
        target = np.array([[s_i, POLE_SCALE], [-q[blk] / POLE_SCALE, s_i]])
        tev, tvec = np.linalg.eig(target)
        tvec = tvec[:, [int(np.argmin(np.abs(tev - l1))), int(np.argmin(np.abs(tev - l2)))]].real
        bb[2 * blk:2 * blk + 2] = tvec @ np.vstack([bm[[i]].real, np.zeros((1, b.shape[1]))])
        cc[:, 2 * blk:2 * blk + 2] = np.hstack([cm[:, [i]].real, np.zeros((c.shape[0], 1))]
                                               ) @ np.linalg.inv(tvec)
        blk += 1
    return sig, q, bb, cc, d.copy()


def assemble(sigma: np.ndarray, q: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray
             ) -> tuple[np.ndarray, ...]:
    """The state-space (A, B, C, D) of the block structure."""
    blocks = [np.array([[s, POLE_SCALE], [-qq / POLE_SCALE, s]]) for s, qq in zip(sigma, q,
                                                                                  strict=True)]
    a = linalg.block_diag(*blocks) if blocks else np.zeros((0, 0))
    return a, np.asarray(b, dtype=float), np.asarray(c, dtype=float), np.asarray(d, dtype=float)
