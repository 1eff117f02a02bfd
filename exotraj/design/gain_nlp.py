"""The gain NLP of the fixed-structure design: grid bounds of sigma_max, posed for Ipopt.

For the copy structure (``exotraj.design.structured``) the controller is a static gain
u = K [y; x_c] on the augmented plant, so at each frequency the weighted closed loop w -> z is
G = P11 + P12 (I - K P22)^-1 K P21 with the augmented plant's response precomputed: K enters a
3 x 3 complex solve only.

- Continuous constraints at each grid point w_k: with H_k = G(j w_k) G(j w_k)^H (n_z x n_z) the
  smooth Schatten bound
      log(tr(H_k^p)) / p <= l,      p = 2^SQUARINGS = 256,
  which is >= log sigma_max(G)^2 and exceeds it by at most log(m) / p when m singular values
  tie (sigma_max over-estimated by <= 0.43 % with all 9 tied; p = 64 allowed 1.7 %, comparable
  to the gap left to gamma_opt). H_k is divided by its trace before the squarings so every
  power stays in [0, 1]. The epigraph variable l = log gamma^2 takes the max over frequencies.
- Discrete constraints, the 1 kHz loop that runs: the same bound on the zero-order-hold plant at
  z = e^{j w T} with the Tustin controller, i.e. the copies at s = (2 / T) j tan(w T / 2), below
  l + 2 log(DISCRETE_ALLOWANCE), so the discrete norm stays within the issue's 5 %.

The per-frequency bound and its gradient are SX functions mapped over the grid; Ipopt sees them
through a ``casadi.Callback`` whose Jacobian is the mapped gradient (CasADi's own AD of a
mapped function with a shared argument costs one full sweep per variable: 2.3 s per Jacobian
for 60 frequencies, against 30 ms this way).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np
from scipy import signal

from exotraj.design.extended_system import ExtendedSystem
from exotraj.design.structured import CopyStructure, augmented_plant
from exotraj.design.verify import (
    SAMPLE_TIME_S,
    SWEEP_POINTS_PER_DECADE,
    StateSpace,
    close_loop,
    frequency_response,
)

__all__ = [
    "DISCRETE_ALLOWANCE",
    "DISCRETE_BAND",
    "SQUARINGS",
    "GainProblem",
    "GridBounds",
    "bound_functions",
    "discrete_grid",
    "discrete_loop",
    "split_blocks",
    "sweep_peaks",
]

#: Number of squarings of H_k: p = 2^8 = 256 in the Schatten bound.
SQUARINGS = 8
#: The discrete grid's bound is held below this x gamma (inside the issue's 5 %).
DISCRETE_ALLOWANCE = 1.03
#: The discrete grid spans this fraction of the Nyquist frequency pi / T: below 1 % the ZOH +
#: Tustin loop differs from the continuous one by about w T / 2 < 1.6 % in phase, which the
#: continuous grid already bounds.
DISCRETE_BAND = (0.01, 0.999)
#: Peaks of sigma_max added to each grid per refinement round.
PEAKS_PER_ROUND = 6


def bound_functions(
    n_z: int, n_w: int, n_u: int, n_m: int
) -> tuple[ca.Function, ca.Function]:
    """(bound, gradient) of log sigma_max^2 (Schatten-p) at one frequency, of the gain k
    (column-major n_u x n_m) and of the Re/Im parts of P11, P12, P21, P22 there."""
    kv = ca.SX.sym("k", n_u * n_m)
    k = ca.reshape(kv, n_u, n_m)
    shapes = (("p11", n_z, n_w), ("p12", n_z, n_u), ("p21", n_m, n_w), ("p22", n_m, n_u))
    data = [ca.SX.sym(f"{name}{part}", r, c) for name, r, c in shapes for part in "ri"]
    p11r, p11i, p12r, p12i, p21r, p21i, p22r, p22i = data
    # u = (I - K P22)^-1 K P21 w, as a real 2 n_u x 2 n_u solve.
    mr, mi = ca.SX.eye(n_u) - k @ p22r, -k @ p22i
    sol = ca.solve(
        ca.vertcat(ca.horzcat(mr, -mi), ca.horzcat(mi, mr)), ca.vertcat(k @ p21r, k @ p21i)
    )
    xr, xi = sol[:n_u, :], sol[n_u:, :]
    gr, gi = p11r + p12r @ xr - p12i @ xi, p11i + p12r @ xi + p12i @ xr
    hr, hi = gr @ gr.T + gi @ gi.T, gi @ gr.T - gr @ gi.T
    frob2 = ca.trace(hr)
    hr, hi = hr / frob2, hi / frob2
    for _ in range(SQUARINGS):
        hr, hi = hr @ hr - hi @ hi, hr @ hi + hi @ hr
    bound = ca.log(frob2) + ca.log(ca.trace(hr)) / 2**SQUARINGS
    return (
        ca.Function("sigma_bound", [kv, *data], [bound]),
        ca.Function("sigma_bound_grad", [kv, *data], [ca.gradient(bound, kv)]),
    )


class GridBounds(ca.Callback):
    """g(k) = the bound at every grid point; its Jacobian from the mapped gradient."""

    def __init__(
        self, functions: tuple[ca.Function, ca.Function], blocks: list[np.ndarray], n_k: int
    ) -> None:
        """``blocks``: P11, P12, P21, P22 over the grid, each (n_points, rows, columns)."""
        ca.Callback.__init__(self)
        n_points = blocks[0].shape[0]
        self.n_k, self.n_g = n_k, n_points
        stacked = []
        for block in blocks:
            stacked += [np.hstack(list(block.real)), np.hstack(list(block.imag))]
        fmap, gmap = (f.map(n_points) for f in functions)
        kx = ca.MX.sym("k", n_k)
        rep = ca.repmat(kx, 1, n_points)
        self._g = ca.Function("grid_values", [kx], [fmap(rep, *stacked).T])
        self._jac = ca.Function("grid_jacobian", [kx], [gmap(rep, *stacked).T])
        self.construct("grid_bounds", {"enable_fd": False})

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n_k, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n_g, 1)

    def eval(self, arg):
        return [self._g(arg[0])]

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name, inames, onames, opts):
        kx, out = ca.MX.sym("k", self.n_k), ca.MX.sym("out", self.n_g)
        return ca.Function(name, [kx, out], [self._jac(kx)], inames, onames, opts)


def split_blocks(resp: np.ndarray, n_z: int, n_w: int) -> list[np.ndarray]:
    return [resp[:, :n_z, :n_w], resp[:, :n_z, n_w:], resp[:, n_z:, :n_w], resp[:, n_z:, n_w:]]


def discrete_loop(system: ExtendedSystem, controller: tuple[np.ndarray, ...]) -> StateSpace:
    """The 1 kHz closed loop as ``verify_design`` builds it: ZOH plant, Tustin controller."""
    dt = SAMPLE_TIME_S
    a_kd, b_kd, c_kd, d_kd, _ = signal.cont2discrete(controller, dt, "bilinear")
    a_d, b_d, c_d, d_d, _ = signal.cont2discrete(
        (system.A, system.B, system.C, system.D), dt, "zoh"
    )
    nw, nz = system.n_w, system.n_z
    p_d = (
        a_d,
        b_d[:, :nw],
        b_d[:, nw:],
        c_d[:nz],
        c_d[nz:],
        d_d[:nz, :nw],
        d_d[:nz, nw:],
        d_d[nz:, :nw],
        d_d[nz:, nw:],
    )
    return close_loop(system, a_kd, b_kd, c_kd, d_kd, p_d)


def sweep_peaks(
    loop: StateSpace, dt: float | None, n_peaks: int = PEAKS_PER_ROUND
) -> tuple[float, np.ndarray]:
    """(largest sigma_max, frequencies [rad/s] of its n_peaks largest local maxima) of a stable
    ``loop`` on a dense sweep: SWEEP_POINTS_PER_DECADE from 1e-3 rad/s to 10 x its fastest
    pole (continuous) or to the Nyquist frequency (discrete, ``dt`` [s])."""
    fastest = max(np.abs(np.linalg.eigvals(loop[0])).max(), 10.0)
    top = 0.999 * np.pi / dt if dt else 10 * fastest
    omega = np.logspace(-3, np.log10(top), int(SWEEP_POINTS_PER_DECADE * (np.log10(top) + 3)))
    sig = np.linalg.norm(frequency_response(*loop, omega, dt), ord=2, axis=(1, 2))
    idx = [i for i in range(1, len(omega) - 1) if sig[i] >= sig[i - 1] and sig[i] >= sig[i + 1]]
    top_idx = sorted(idx, key=lambda i: -sig[i])[:n_peaks]
    return float(sig.max()), np.sort(omega[top_idx])


def discrete_grid(omega: np.ndarray) -> np.ndarray:
    """The frequencies of ``omega`` where the 1 kHz loop is bounded: DISCRETE_BAND of Nyquist."""
    nyquist = np.pi / SAMPLE_TIME_S
    return np.unique(
        omega[(omega >= DISCRETE_BAND[0] * nyquist) & (omega <= DISCRETE_BAND[1] * nyquist)]
    )


class GainProblem:
    """The gain NLP on one extended system and copy structure; re-posed for each grid."""

    def __init__(self, system: ExtendedSystem, structure: CopyStructure) -> None:
        self.system, self.structure = system, structure
        self.n_m = system.n_y + structure.order
        self.aug = augmented_plant(system, structure)
        self.functions = bound_functions(system.n_z, system.n_w, system.n_u, self.n_m)
        a_d, b_d, c_d, d_d, _ = signal.cont2discrete(
            (system.A, system.B, system.C, system.D), SAMPLE_TIME_S, "zoh"
        )
        self.plant_d: StateSpace = (a_d, b_d, c_d, d_d)

    def continuous_blocks(self, omega: np.ndarray) -> list[np.ndarray]:
        return split_blocks(frequency_response(*self.aug, omega), self.system.n_z, self.system.n_w)

    def discrete_blocks(self, omega: np.ndarray) -> list[np.ndarray]:
        """The augmented blocks of the 1 kHz loop: the ZOH plant at e^{j w T} and the Tustin
        copies, (s I - A_c)^-1 at s = (2 / T) j tan(w T / 2)."""
        st, dt = self.structure, SAMPLE_TIME_S
        p11, p12, p21, p22 = split_blocks(
            frequency_response(*self.plant_d, omega, dt), self.system.n_z, self.system.n_w
        )
        eye = np.eye(st.order)
        s_tustin = 2j / dt * np.tan(omega * dt / 2)
        phi = np.array([np.linalg.inv(s * eye - st.A_c) for s in s_tustin])
        x21 = phi @ (st.B_cy @ p21)
        x22 = phi @ (st.B_cy @ p22 + st.B_cu)
        return [p11, p12, np.concatenate([p21, x21], axis=1), np.concatenate([p22, x22], axis=1)]

    def solve(
        self,
        gain0: np.ndarray,
        scale: np.ndarray,
        grid: np.ndarray,
        grid_d: np.ndarray,
        trust: float,
        max_iter: int,
        ipopt_options: tuple[tuple[str, object], ...] = (),
    ) -> tuple[np.ndarray, Callable[[np.ndarray], float], int, str]:
        """(gain, gamma_of, iterations, status) of min l s.t. the grid bounds, from ``gain0``;
        gamma_of(k) evaluates the objective, exp(max bound / 2), at any gain on this grid."""
        blocks = self.continuous_blocks(grid)
        if grid_d.size:
            blocks_d = self.discrete_blocks(grid_d)
            blocks = [np.concatenate([c, d]) for c, d in zip(blocks, blocks_d, strict=True)]
        n_k = gain0.size
        bounds = GridBounds(self.functions, blocks, n_k)
        shift = np.r_[np.zeros(grid.size), np.full(grid_d.size, 2 * np.log(DISCRETE_ALLOWANCE))]
        xi, lg = ca.MX.sym("xi", n_k), ca.MX.sym("l")
        k0, sc = gain0.ravel(order="F"), scale.ravel(order="F")
        g = bounds(k0 + sc * xi) - lg - shift
        lg0 = float(np.max(np.array(bounds(k0)).ravel() - shift))
        # A solver's own options, passed through unchanged (ipopt_options: any values; CasADi
        # checks each one at run time).
        opts: dict[str, Any] = {
            "ipopt.max_iter": max_iter,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",  # no banner on stdout: `exotraj design --json` prints JSON only
            "print_time": False,
            "ipopt.hessian_approximation": "limited-memory",
            "ipopt.tol": 1e-8,
            "ipopt.acceptable_tol": 1e-6,
            "ipopt.acceptable_iter": 5,
        }
        opts.update({f"ipopt.{k}": v for k, v in ipopt_options})
        solver = ca.nlpsol(
            "structured_design", "ipopt", {"x": ca.vertcat(xi, lg), "f": lg, "g": g}, opts
        )
        # l is boxed above by the start (the start is feasible) and free below.
        res = solver(
            x0=np.r_[np.zeros(n_k), lg0],
            lbg=-np.inf,
            ubg=0.0,
            lbx=np.r_[np.full(n_k, -trust), -np.inf],
            ubx=np.r_[np.full(n_k, trust), lg0 + 1e-6],
        )
        stats = solver.stats()
        z = np.array(res["x"]).ravel()
        gain = (k0 + sc * z[:n_k]).reshape(gain0.shape, order="F")

        def gamma_of(k: np.ndarray) -> float:
            """The NLP's objective at gain ``k``: the largest grid bound, as a gamma."""
            values = np.array(bounds(np.asarray(k).ravel(order="F"))).ravel() - shift
            return float(np.exp(0.5 * values.max()))

        return gain, gamma_of, int(stats["iter_count"]), str(stats["return_status"])
