"""The fixed-structure robust 2-DOF design as a CasADi NLP solved by Ipopt.

Decision variables: the block controller of ``controller_form`` (poles sigma_i, q_i; B, C, D),
the epigraph variable l = log gamma^2, and a lower-triangular L (closed-loop stability).

- Objective: min l.
- Frequency constraints at each grid point w_k: with H_k = G(j w_k) G(j w_k)^H (the weighted
  closed loop w -> z, n_z x n_z), the smooth Schatten bound
      log(tr(H_k^p)) / p <= l,      p = 2^SQUARINGS,
  which is >= log sigma_max(G)^2 and exceeds it by at most log(m) / p when m singular values tie
  (p = 32: sigma_max over-estimated by <= 1.7 % for 3 tied values). It is exact-gradient smooth
  (the epigraph handles the max over frequencies), needs no eigenvalues nor slack matrices;
  H_k is divided by its trace ||G||_F^2 before the squarings, so every power stays in [0, 1].
  G = P11 + P12 (I - K P22)^-1 K P21 with the plant's frequency response precomputed and K(j w)
  from the 2x2 blocks in closed form.
- Stability: (A_loop + alpha I)^T P + P (A_loop + alpha I) + I = 0 with P = L L^T, on the loop
  of plant mechanics + motors + controller (the weights are outside the loop), in coordinates
  balanced at the warm start: a Lyapunov certificate that every closed-loop pole has
  Re <= -alpha (``STABILITY_MARGIN_RAD_S``).
- Controller poles: |s| <= pole_limit_rad_s by the Jury conditions of each block.

The grid is refined in rounds: after each solve a dense sweep finds the peaks of sigma_max,
the peak frequencies join the grid, and the NLP is re-solved from the previous optimum.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy import linalg

from exotraj.design.controller_form import POLE_SCALE, assemble, block_form, reduce_controller
from exotraj.design.extended_system import ExtendedSystem
from exotraj.design.hinf_reference import synthesize_full_order
from exotraj.design.verify import (
    DesignResult,
    close_loop,
    frequency_response,
    sweep_norm,
    verify_design,
)
from exotraj.errors import DesignError

__all__ = ["SynthesisOptions", "synthesize_controller", "synthesize_reduced"]

#: Number of squarings of H_k: p = 2^5 = 32 in the Schatten bound.
SQUARINGS = 5
#: Lyapunov margin: closed-loop poles certified with Re <= -this [rad/s].
STABILITY_MARGIN_RAD_S = 0.5
#: The epigraph variable is bounded below by this fraction of the full-order optimum.
GAMMA_FLOOR_FRACTION = 0.8
#: The warm start residualizes modes faster than this fraction of the pole limit.
WARM_START_POLE_FRACTION = 0.9


@dataclass(frozen=True, slots=True)
class SynthesisOptions:
    """Controller order (even, 2x2 blocks), pole limit [rad/s], grid and solver settings.

    grid_points: initial log grid from grid_min_rad_s to grid_max_rad_s; refine_rounds: grid
    refinement rounds (each adds the dense sweep's peaks); max_iter: Ipopt iterations per
    round; lyapunov: enforce closed-loop stability by the Lyapunov certificate inside the NLP
    (exact but slow: 231 extra equalities for order 12); otherwise each round is confined to a
    box of +- trust_region x the largest entry of each matrix around its start, and an
    unstable optimum is rejected for the previous one by the stability check that follows every
    solve; ipopt_options: passed to Ipopt unchanged.
    """

    order: int = 12
    pole_limit_rad_s: float = 2 * np.pi * 100
    grid_points: int = 40
    grid_min_rad_s: float = 0.1
    grid_max_rad_s: float = 3000.0
    refine_rounds: int = 3
    max_iter: int = 300
    lyapunov: bool = False
    trust_region: float = 0.5
    ipopt_options: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        if self.order < 2 or self.order % 2:
            raise DesignError(f"order = {self.order}: expected an even order >= 2 (2x2 blocks)")
        if not self.pole_limit_rad_s > 0 or not 0 < self.grid_min_rad_s < self.grid_max_rad_s:
            raise DesignError("pole_limit_rad_s and the grid bounds must be > 0, min < max")


def _loop_part(system: ExtendedSystem) -> tuple[np.ndarray, ...]:
    """(A, B2, C2) of the states inside the feedback loop (mechanics and motors)."""
    idx = np.r_[system.state_group("theta"), system.state_group("theta_dot"),
                system.state_group("motor")]
    a, _, b2, _, c2, *_ = system.partition()
    return a[np.ix_(idx, idx)], b2[idx], c2[:, idx]


class _Problem:
    """The NLP for one extended system and block count; rebuilt for each grid."""

    def __init__(self, system: ExtendedSystem, n_blocks: int, pole_limit: float,
                 scale_c: float, balance: np.ndarray) -> None:
        self.system, self.nb = system, n_blocks
        nu, ny, nz, nw = system.n_u, system.n_y, system.n_z, system.n_w
        nk = 2 * n_blocks
        self.sizes = [("sigma", n_blocks), ("q", n_blocks), ("B", nk * ny), ("C", nu * nk),
                      ("D", nu * ny)]
        a_l, b_l, c_l = _loop_part(system)
        n_loop = a_l.shape[0] + nk
        self.n_loop = n_loop
        self.n_tri = n_loop * (n_loop + 1) // 2
        n_ctrl = sum(s for _, s in self.sizes)
        self.n_ctrl = n_ctrl
        x = ca.SX.sym("x", n_ctrl)
        tri = ca.SX.sym("L", self.n_tri)
        parts, k = {}, 0
        for name, size in self.sizes:
            parts[name] = x[k:k + size]
            k += size
        sig = POLE_SCALE * parts["sigma"]
        q = POLE_SCALE**2 * parts["q"]
        bk = ca.reshape(parts["B"], nk, ny)
        ck = ca.reshape(parts["C"], nu, nk)
        dk = ca.reshape(parts["D"], nu, ny)
        self.scales = (POLE_SCALE, POLE_SCALE**2)
        # One-frequency function: inputs (x, w, Re/Im of P11, P12, P21, P22).
        w = ca.SX.sym("w")
        p11r, p11i = ca.SX.sym("p11r", nz, nw), ca.SX.sym("p11i", nz, nw)
        p12r, p12i = ca.SX.sym("p12r", nz, nu), ca.SX.sym("p12i", nz, nu)
        p21r, p21i = ca.SX.sym("p21r", ny, nw), ca.SX.sym("p21i", ny, nw)
        p22r, p22i = ca.SX.sym("p22r", ny, nu), ca.SX.sym("p22i", ny, nu)
        kr, ki = dk, ca.SX.zeros(nu, ny)
        for i in range(n_blocks):
            # (s - A_i)^-1 = [[s - sig, ws], [-q/ws, s - sig]] / ((s - sig)^2 + q), s = j w.
            den_r, den_i = sig[i] ** 2 - w**2 + q[i], -2 * sig[i] * w
            mag = den_r**2 + den_i**2
            inv_r, inv_i = den_r / mag, -den_i / mag  # 1 / den
            m_r = ca.vertcat(ca.horzcat(-sig[i], POLE_SCALE),
                             ca.horzcat(-q[i] / POLE_SCALE, -sig[i]))
            m_i = w * ca.SX.eye(2)
            r_r, r_i = m_r * inv_r - m_i * inv_i, m_r * inv_i + m_i * inv_r
            cb = ck[:, 2 * i:2 * i + 2]
            bb = bk[2 * i:2 * i + 2, :]
            kr += cb @ r_r @ bb
            ki += cb @ r_i @ bb
        # (I - K P22)^-1 K P21 via a real 2n x 2n solve.
        mr = ca.SX.eye(nu) - (kr @ p22r - ki @ p22i)
        mi = -(kr @ p22i + ki @ p22r)
        rhs_r, rhs_i = kr @ p21r - ki @ p21i, kr @ p21i + ki @ p21r
        big = ca.vertcat(ca.horzcat(mr, -mi), ca.horzcat(mi, mr))
        sol = ca.solve(big, ca.vertcat(rhs_r, rhs_i))
        xr, xi = sol[:nu, :], sol[nu:, :]
        gr = p11r + p12r @ xr - p12i @ xi
        gi = p11i + p12r @ xi + p12i @ xr
        hr = gr @ gr.T + gi @ gi.T
        hi = gi @ gr.T - gr @ gi.T
        frob2 = ca.trace(hr)  # ||G||_F^2: normalizing by it keeps every power in [0, 1]
        hr, hi = hr / frob2, hi / frob2
        for _ in range(SQUARINGS):
            hr, hi = hr @ hr - hi @ hi, hr @ hi + hi @ hr
        bound = ca.log(frob2) + ca.log(ca.trace(hr)) / 2**SQUARINGS
        self.freq_fun = ca.Function("sigma_bound", [x, w, p11r, p11i, p12r, p12i, p21r, p21i,
                                                    p22r, p22i], [bound])
        self.k_fun = ca.Function("k_of_w", [x, w], [kr, ki])
        # Stability: Lyapunov certificate on the balanced loop matrix.
        a_loop = ca.vertcat(ca.horzcat(a_l + b_l @ dk @ c_l, b_l @ ck),
                            ca.horzcat(bk @ c_l, self._a_k(sig, q)))
        t_bal = balance
        a_bal = ca.mtimes([np.diag(1 / t_bal), a_loop, np.diag(t_bal)]) + \
            STABILITY_MARGIN_RAD_S * ca.SX.eye(n_loop)
        lmat = ca.SX.zeros(n_loop, n_loop)
        for k, (i, j) in enumerate(zip(*np.tril_indices(n_loop), strict=True)):
            lmat[int(i), int(j)] = tri[k]  # row-major lower triangle
        pmat = lmat @ lmat.T
        lyap = a_bal.T @ pmat + pmat @ a_bal + ca.SX.eye(n_loop)
        self.lyap = ca.vertcat(*[lyap[i, j] for i in range(n_loop) for j in range(i + 1)])
        self.lyap_fun = ca.Function("lyap", [x, tri], [self.lyap])
        self.a_loop_fun = ca.Function("a_loop", [x], [a_bal])
        # Jury conditions in the scaled coefficients, radius R.
        a1, a0 = -2 * sig, sig**2 + q
        rr = pole_limit
        self.jury = ca.vertcat((a0 - rr**2) / rr**2, -(rr**2 + a1 * rr + a0) / rr**2,
                               -(rr**2 - a1 * rr + a0) / rr**2)
        self.jury_fun = ca.Function("jury", [x], [self.jury])
        self.n_jury = self.jury.shape[0]

    @staticmethod
    def _a_k(sig, q):
        n = sig.shape[0]
        a = ca.SX.zeros(2 * n, 2 * n)
        for i in range(n):
            a[2 * i, 2 * i], a[2 * i + 1, 2 * i + 1] = sig[i], sig[i]
            a[2 * i, 2 * i + 1] = POLE_SCALE
            a[2 * i + 1, 2 * i] = -q[i] / POLE_SCALE
        return a

    def _floor(self, x: np.ndarray) -> np.ndarray:
        """Per-entry absolute trust-region floor: each matrix's largest entry."""
        out, k = [], 0
        for _, size in self.sizes:
            out.append(np.full(size, np.abs(x[k:k + size]).max() + 1e-12))
            k += size
        return np.concatenate(out)

    def pack(self, sigma, q, b, c, d) -> np.ndarray:
        return np.concatenate([np.asarray(sigma) / POLE_SCALE, np.asarray(q) / POLE_SCALE**2,
                               np.asarray(b).ravel(order="F"), np.asarray(c).ravel(order="F"),
                               np.asarray(d).ravel(order="F")])

    def unpack(self, x: np.ndarray) -> tuple[np.ndarray, ...]:
        nu, ny, nb = self.system.n_u, self.system.n_y, self.nb
        out, k = [], 0
        for _, size in self.sizes:
            out.append(np.asarray(x[k:k + size]).ravel())
            k += size
        return (out[0] * POLE_SCALE, out[1] * POLE_SCALE**2, out[2].reshape(2 * nb, ny,
                order="F"), out[3].reshape(nu, 2 * nb, order="F"),
                out[4].reshape(nu, ny, order="F"))

    def solve(self, x0: np.ndarray, grid: np.ndarray, max_iter: int, ipopt_options: dict,
              lyapunov: bool, trust_region: float, gamma_floor: float
              ) -> tuple[np.ndarray, float, int, str]:
        s = self.system
        a, b, c, d = s.A, s.B, s.C, s.D
        resp = frequency_response(a, b, c, d, grid)  # (n_w, n_z + n_y, n_w + n_u)
        nz, nw = s.n_z, s.n_w
        blocks = [resp[:, :nz, :nw], resp[:, :nz, nw:], resp[:, nz:, :nw], resp[:, nz:, nw:]]
        fmap = self.freq_fun.map(len(grid))
        # Decision variables scaled by each matrix's largest warm-start entry.
        var_scale = self._floor(x0)
        xi = ca.MX.sym("xi", self.n_ctrl)
        xm, lgm, trim = xi * var_scale, ca.MX.sym("l"), ca.MX.sym("L", self.n_tri)
        args = [ca.repmat(xm, 1, len(grid)), ca.DM(grid).T]
        for blk in blocks:
            args += [ca.DM(np.hstack(list(blk.real))), ca.DM(np.hstack(list(blk.imag)))]
        bounds = fmap(*args).T
        # Warm start of L from the Lyapunov equation at x0.
        a_bal = np.array(self.a_loop_fun(x0))
        if np.linalg.eigvals(a_bal).real.max() >= 0:
            raise DesignError("warm start is not stabilizing with the Lyapunov margin "
                              f"{STABILITY_MARGIN_RAD_S} rad/s")
        pm = linalg.solve_continuous_lyapunov(a_bal.T, -np.eye(a_bal.shape[0]))
        l0 = np.linalg.cholesky(0.5 * (pm + pm.T))[np.tril_indices(self.n_loop)]
        lg0 = float(np.max(np.array(ca.Function("b", [xi], [bounds])(x0 / var_scale))))
        n_in = bounds.shape[0] + self.n_jury
        g = ca.vertcat(bounds - lgm, self.jury_fun(xm))
        xi0 = x0 / var_scale
        # l is boxed: below by the full-order optimum (no controller beats it; a grid can
        # only under-estimate by little), above by 4x the start; a free epigraph variable lets
        # the limited-memory Hessian take unbounded steps.
        lbx = np.r_[xi0 - trust_region, 2 * np.log(gamma_floor)]
        ubx = np.r_[xi0 + trust_region, lg0 + 2 * np.log(4.0)]
        z0 = np.r_[xi0, lg0 + 1e-3]
        z = ca.vertcat(xi, lgm)
        if lyapunov:
            z, g = ca.vertcat(z, trim), ca.vertcat(g, self.lyap_fun(xm, trim))
            lbx, ubx = np.r_[lbx, np.full(self.n_tri, -np.inf)], np.r_[ubx, np.full(self.n_tri,
                                                                               np.inf)]
            z0 = np.r_[z0, l0]
        n_eq = self.n_tri if lyapunov else 0
        opts = {"ipopt.max_iter": max_iter, "ipopt.print_level": 0, "print_time": False,
                "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-7,
                "ipopt.acceptable_tol": 1e-5, "ipopt.acceptable_iter": 10}
        opts.update({f"ipopt.{k}": v for k, v in ipopt_options.items()})
        solver = ca.nlpsol("design", "ipopt", {"x": z, "f": lgm, "g": g}, opts)
        lbg = np.r_[np.full(n_in, -np.inf), np.zeros(n_eq)]
        ubg = np.r_[np.zeros(n_in), np.zeros(n_eq)]
        res = solver(x0=z0, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx)
        stats = solver.stats()
        zopt = np.array(res["x"]).ravel()
        return (zopt[:self.n_ctrl] * var_scale, float(np.exp(0.5 * zopt[self.n_ctrl])),
                int(stats["iter_count"]), str(stats["return_status"]))


def _peaks(system: ExtendedSystem, controller, grid: np.ndarray, n_peaks: int = 6
           ) -> np.ndarray:
    """Frequencies of the largest local maxima of sigma_max on a dense sweep, not on the grid."""
    cl = close_loop(system, *controller)
    top = 10 * max(np.abs(np.linalg.eigvals(cl[0])).max(), 10.0)
    omega = np.logspace(-3, np.log10(top), 1500)
    sig = np.linalg.norm(frequency_response(*cl, omega), ord=2, axis=(1, 2))
    idx = [i for i in range(1, len(omega) - 1) if sig[i] >= sig[i - 1] and sig[i] >= sig[i + 1]]
    idx = sorted(idx, key=lambda i: -sig[i])[:n_peaks]
    new = [omega[i] for i in idx if np.min(np.abs(np.log(grid / omega[i]))) > 1e-3]
    return np.array(new)


def synthesize_reduced(system: ExtendedSystem, order: int = 12,
                       pole_limit_rad_s: float = 2 * np.pi * 100) -> DesignResult:
    """The NLP's warm start as a design: full-order optimum, fast modes residualized,
    balanced truncation to ``order``; verified like every design (gamma = its sweep norm)."""
    t0 = time.perf_counter()
    full = synthesize_full_order(system, cross_check_slycot=False)
    red = reduce_controller(full.A, full.B, full.C, full.D, order,
                            WARM_START_POLE_FRACTION * pole_limit_rad_s)
    cl = close_loop(system, *red)
    if np.linalg.eigvals(cl[0]).real.max() >= 0:
        raise DesignError(f"the order-{order} reduction of the full-order controller does not "
                          "stabilize the loop; raise the order or the pole limit")
    gamma = sweep_norm(*cl)[0]
    return verify_design(system, red, gamma, reference_gamma=full.gamma_opt,
                         solve_time_s=time.perf_counter() - t0,
                         notes=(f"full order {full.order} at gamma {full.gamma:.4g}, "
                                f"reduced to {red[0].shape[0]}",))


def synthesize_controller(system: ExtendedSystem, options: SynthesisOptions | None = None
                          ) -> DesignResult:
    """Design the fixed-structure controller on ``system``, then verify it (``verify_design``)."""
    opt = options or SynthesisOptions()
    t0 = time.perf_counter()
    full = synthesize_full_order(system, cross_check_slycot=False)
    n_blocks = opt.order // 2
    red = reduce_controller(full.A, full.B, full.C, full.D, opt.order,
                            WARM_START_POLE_FRACTION * opt.pole_limit_rad_s)
    sigma, q, b, c, d = block_form(*red, n_blocks)
    ws = assemble(sigma, q, b, c, d)
    cl = close_loop(system, *ws)
    if np.linalg.eigvals(cl[0]).real.max() >= 0:
        raise DesignError("the reduced full-order controller does not stabilize the loop; "
                          "raise the order or the pole limit")
    gamma_ws = sweep_norm(*cl)[0]
    a_l, b_l, c_l = _loop_part(system)
    a_loop = np.block([[a_l + b_l @ ws[3] @ c_l, b_l @ ws[2]], [ws[1] @ c_l, ws[0]]])
    _, balance = linalg.matrix_balance(a_loop, permute=False, separate=True)
    balance = balance[0]
    prob = _Problem(system, n_blocks, opt.pole_limit_rad_s, gamma_ws**2, balance)
    x = prob.pack(sigma, q, b, c, d)
    grid = np.logspace(np.log10(opt.grid_min_rad_s), np.log10(opt.grid_max_rad_s),
                       opt.grid_points)
    iterations, notes, gamma = 0, [f"warm start: order {opt.order}, sweep norm "
                                   f"{gamma_ws:.4g}"], gamma_ws
    best = (gamma_ws, x, gamma_ws)
    for rnd in range(opt.refine_rounds + 1):
        x_new, gamma, its, status = prob.solve(x, grid, opt.max_iter, dict(opt.ipopt_options),
                                              opt.lyapunov, opt.trust_region,
                                              GAMMA_FLOOR_FRACTION * full.gamma_opt)
        iterations += its
        ctrl = assemble(*prob.unpack(x_new))
        cl = close_loop(system, *ctrl)
        stable = np.linalg.eigvals(cl[0]).real.max() < 0
        true = sweep_norm(*cl)[0] if stable else np.inf
        notes.append(f"round {rnd}: {len(grid)} frequencies, gamma {gamma:.4g}, sweep "
                     f"{true:.4g}, {its} iterations, {status}")
        if true < best[0]:
            best = (true, x_new, gamma)
        x = x_new if stable else best[1]
        new = _peaks(system, ctrl, grid)
        if new.size == 0:
            break
        grid = np.sort(np.r_[grid, new])
    controller = assemble(*prob.unpack(best[1]))
    elapsed = time.perf_counter() - t0
    return verify_design(system, controller, best[2], reference_gamma=full.gamma_opt,
                         solve_time_s=elapsed, iterations=iterations, notes=tuple(notes))
