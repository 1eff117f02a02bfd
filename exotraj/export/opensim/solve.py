"""The small inverse kinematics that fits a motion onto an OpenSim model, frame by frame.

Each frame is a weighted nonlinear least-squares problem in the model's free coordinates: each
``PoseTarget`` asks a body to take an orientation (error: the rotation vector of
``R_target^T R_body`` [rad]) and / or to put its origin at a position (error [m] divided by
``LENGTH_SCALE_M``, so that 1 cm weighs as 0.1 rad), times its weight. A planted foot is a
target of weight ``PLANTED_WEIGHT``, a thousand times the segments' orientation targets, so it
acts as a constraint: the motion's trunk and thighs are kept as far as the feet allow and the
knees and ankles take up the difference in segment lengths. Solved by Levenberg-Marquardt with
a forward-difference Jacobian (all perturbations in one batched forward kinematics), the
coordinates held inside the model's ranges; every ``stride``-th frame first, then all frames at
once from the interpolation of those.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.export.opensim.kinematics import body_poses
from exotraj.export.opensim.model import OsimModel

__all__ = ["LENGTH_SCALE_M", "PLANTED_WEIGHT", "IkProblem", "IkSolution", "PoseTarget",
           "rotation_vector", "solve_ik"]

#: A position error of this length weighs as 1 rad of orientation error [m].
LENGTH_SCALE_M = 0.1
#: The weight of a planted foot (a segment's orientation target weighs 1 to 10).
PLANTED_WEIGHT = 1000.0
_STEP = 1e-6  # forward-difference step [rad] or [m]


@dataclass(frozen=True, slots=True)
class PoseTarget:
    """``body``'s orientation (n, 3, 3) and / or origin (n, 3) [m] in ground, with per-frame
    weights (n,) (0: no target at that frame)."""

    body: str
    rotation: np.ndarray | None
    rotation_weight: np.ndarray
    position: np.ndarray | None = None
    position_weight: np.ndarray | None = None


@dataclass(frozen=True, slots=True)
class IkProblem:
    """Find ``variables`` (coordinate names) at each of n frames; the other coordinates take
    ``fixed`` (name -> (n,)); ``initial`` (n, nv) is the guess each frame starts from."""

    model: OsimModel
    variables: tuple[str, ...]
    fixed: dict[str, np.ndarray]
    targets: tuple[PoseTarget, ...]
    initial: np.ndarray


@dataclass(frozen=True, slots=True)
class IkSolution:
    """``values`` (n, nv) of the problem's variables; ``cost`` (n,) the final weighted sum of
    squares; ``iterations`` (n,)."""

    variables: tuple[str, ...]
    values: np.ndarray
    cost: np.ndarray
    iterations: np.ndarray


def rotation_vector(r: np.ndarray) -> np.ndarray:
    """(..., 3) rotation vectors [rad] of rotation matrices (..., 3, 3)."""
    cos = np.clip(0.5 * (np.trace(r, axis1=-2, axis2=-1) - 1.0), -1.0, 1.0)
    angle = np.arccos(cos)
    axis = np.stack([r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0],
                     r[..., 1, 0] - r[..., 0, 1]], axis=-1)
    sin = np.sin(angle)
    scale = np.where(sin > 1e-9, angle / (2.0 * np.where(sin > 1e-9, sin, 1.0)), 0.5)
    return axis * scale[..., None]


def _residuals(problem: IkProblem, frames: np.ndarray, x: np.ndarray, positions: bool = True,
               cap: float = np.inf) -> np.ndarray:
    """(f, m, n_res) residuals of ``frames`` (f,) at m candidate points each, ``x`` (f, m, nv);
    ``positions`` False: the orientation targets alone; no weight above ``cap``."""
    f, m, _ = x.shape
    q = {name: np.repeat(values[frames], m) for name, values in problem.fixed.items()}
    q |= {name: x[:, :, i].reshape(-1) for i, name in enumerate(problem.variables)}
    poses = body_poses(problem.model, q, {t.body for t in problem.targets})
    parts = []
    for t in problem.targets:
        pose = poses[t.body].reshape(f, m, 4, 4)
        if t.rotation is not None:
            target = np.swapaxes(t.rotation[frames], -1, -2)[:, None]
            err = rotation_vector(target @ pose[..., :3, :3])
            parts.append(np.minimum(t.rotation_weight[frames], cap)[:, None, None] * err)
        if positions and t.position is not None and t.position_weight is not None:
            err = (pose[..., :3, 3] - t.position[frames, None]) / LENGTH_SCALE_M
            parts.append(np.minimum(t.position_weight[frames], cap)[:, None, None] * err)
    return np.concatenate(parts, axis=2)


def _cost(r: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", r, r)


def _step(jac: np.ndarray, res: np.ndarray, lam: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """Levenberg-Marquardt steps (a, nv) of Jacobians (a, n_res, nv) and residuals (a, n_res)."""
    jtj = np.swapaxes(jac, 1, 2) @ jac
    jtr = np.einsum("arv,ar->av", jac, res)
    damp = lam[:, None, None] * (jtj * eye + 1e-9 * eye)
    return np.linalg.solve(jtj + damp, -jtr[..., None])[..., 0]


@dataclass(frozen=True, slots=True)
class _Stage:
    """Which variables move (nv,) bool, whether the position targets count, the largest
    weight."""

    free: np.ndarray
    positions: bool = True
    cap: float = np.inf


def _solve_frames(problem: IkProblem, frames: np.ndarray, x0: np.ndarray, bounds: np.ndarray,
                  stage: _Stage, max_iterations: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Levenberg-Marquardt on each of ``frames`` at once, from ``x0`` (f, nv), the ``stage``'s
    variables moving inside ``bounds`` (2, nv): (x, cost, iterations); a frame stops when its
    step no longer lowers its cost."""
    lower, upper = bounds
    x = np.clip(x0, lower, upper)
    f = x.shape[0]
    free = np.flatnonzero(stage.free)
    nv = len(free)
    lam = np.full(f, 1e-3)
    weights = (stage.positions, stage.cap)
    cost = _cost(_residuals(problem, frames, x[:, None], *weights)[:, 0])
    active = np.ones(f, dtype=bool)
    iterations = np.zeros(f, dtype=int)
    eye = np.eye(nv)
    for _ in range(max_iterations):
        idx = np.flatnonzero(active)
        if not len(idx):
            break
        steps = np.zeros((nv + 1, x.shape[1]))
        steps[1 + np.arange(nv), free] = _STEP
        res = _residuals(problem, frames[idx], x[idx, None] + steps[None], *weights)
        jac = np.swapaxes((res[:, 1:] - res[:, :1]) / _STEP, 1, 2)  # (a, n_res, nv)
        # A variable on a bound that the step would push outward is held for this step (the
        # held set grows until no step pushes outward).
        xf = x[idx][:, free]
        held = np.zeros(xf.shape, dtype=bool)
        for _ in range(nv):
            step = _step(jac * ~held[:, None, :], res[:, 0], lam[idx], eye)
            out = ((xf <= lower[free]) & (step < 0)) | ((xf >= upper[free]) & (step > 0))
            if not (out & ~held).any():
                break
            held |= out
        trial = x[idx].copy()
        trial[:, free] = np.clip(trial[:, free] + step, lower[free], upper[free])
        c_trial = _cost(_residuals(problem, frames[idx], trial[:, None], *weights)[:, 0])
        better = c_trial < cost[idx]
        moved = idx[better]
        x[moved], cost[moved] = trial[better], c_trial[better]
        lam[moved] = np.maximum(lam[moved] / 10.0, 1e-9)
        lam[idx[~better]] *= 10.0
        iterations[idx] += 1
        done = (better & (np.max(np.abs(step), axis=1) < 1e-9)) | (lam[idx] > 1e6)
        active[idx[done]] = False
    return x, cost, iterations


def _staged(problem: IkProblem, frames: np.ndarray, x: np.ndarray, bounds: np.ndarray,
            max_iterations: int) -> np.ndarray:
    """``frames`` solved at once from ``x`` (f, nv) in stages: the orientations alone; the
    root translations alone; then everything, the weights capped at 10, 100, then as given
    (a penalty continuation: the stiff planted-foot targets do not stall the first steps)."""
    coords = problem.model.coordinates
    every = np.ones(len(problem.variables), dtype=bool)
    root = np.array([not coords[v].rotational and coords[v].joint == coords[
        problem.variables[0]].joint for v in problem.variables])
    for stage in (_Stage(every, positions=False), _Stage(root),
                  *(_Stage(every, cap=c) for c in (10.0, 100.0, np.inf))):
        x, _, _ = _solve_frames(problem, frames, x, bounds, stage, max_iterations)
    return x


def _walked(problem: IkProblem, frames: np.ndarray, bounds: np.ndarray, max_iterations: int
            ) -> np.ndarray:
    """``frames`` solved along the motion: the one nearest the model's neutral pose staged,
    then each neighbour from the one before it, forward and backward in time. Walking keeps
    the planted feet on the branch where they are planted as the model's ranges bind
    (Rajagopal's ankle stops at 30 deg of dorsiflexion, short of the seated posture)."""
    coords = problem.model.coordinates
    every = np.ones(len(problem.variables), dtype=bool)
    rotational = np.array([coords[v].rotational for v in problem.variables])
    start = problem.initial[frames]
    first = int(np.argmin(np.abs(start[:, rotational]).sum(axis=1)))
    out = np.empty_like(start)
    out[first] = _staged(problem, frames[first:first + 1], start[first:first + 1], bounds,
                         max_iterations)[0]
    for order in (range(first + 1, len(frames)), range(first - 1, -1, -1)):
        previous = out[first]
        for j in order:
            x, _, _ = _solve_frames(problem, frames[j:j + 1], previous[None], bounds,
                                    _Stage(every), max_iterations)
            out[j] = previous = x[0]
    return out


def solve_ik(problem: IkProblem, stride: int = 10, max_iterations: int = 60) -> IkSolution:
    """Solve every ``stride``-th frame (``_staged`` from its guess and ``_walked``, the better
    of the two), then every frame at once from the linear interpolation of those solutions."""
    coords = problem.model.coordinates
    bounds = np.array([[coords[v].lower for v in problem.variables],
                       [coords[v].upper for v in problem.variables]])
    n = len(problem.targets[0].rotation_weight)
    coarse = np.unique(np.r_[np.arange(0, n, stride), n - 1])
    # two ways to the coarse frames; each frame keeps the one of lower cost
    candidates = (_staged(problem, coarse, problem.initial[coarse], bounds, max_iterations),
                  _walked(problem, coarse, bounds, max_iterations))
    costs = [_cost(_residuals(problem, coarse, c[:, None])[:, 0]) for c in candidates]
    x = np.where((costs[0] <= costs[1])[:, None], *candidates)
    guess = np.column_stack([np.interp(np.arange(n), coarse, x[:, i])
                             for i in range(len(problem.variables))])
    values, cost, iterations = _solve_frames(problem, np.arange(n), guess, bounds,
                                             _Stage(np.ones(len(problem.variables), bool)),
                                             max_iterations)
    return IkSolution(problem.variables, values, cost, iterations)
