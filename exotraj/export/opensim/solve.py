"""The small inverse kinematics that fits a motion onto an OpenSim model, frame by frame.

Each frame is a weighted nonlinear least-squares problem in the model's free coordinates: each
``PoseTarget`` asks a body to take an orientation (error: the rotation vector of
``R_target^T R_body`` [rad]) and / or to put its origin at a position (error [m] divided by
``LENGTH_SCALE_M``, so that 1 cm weighs as 0.1 rad), times its weight. A planted foot is a
target of weight ``PLANTED_WEIGHT``, a thousand times the segments' orientation targets, so it
acts as a constraint: the motion's trunk and thighs are kept as far as the feet allow and the
knees and ankles take up the difference in segment lengths. Solved by Levenberg-Marquardt with
the analytic Jacobian (``KinematicTree.jacobians``), the coordinates held inside the model's
ranges; every ``stride``-th frame first, then all frames at once from the interpolation of
those. A frame stops when a step lowers its cost by less than ``FTOL`` of it and the undamped
step would too: the problem is stiff (the planted feet) and has nearly flat directions, so the
answer is defined to that tolerance (a few 1e-6 rad on gait2392's fits of the shipped motions),
not to the round-off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.export.opensim.kinematics import compile_tree
from exotraj.export.opensim.model import OsimModel

__all__ = ["LENGTH_SCALE_M", "PLANTED_WEIGHT", "IkProblem", "IkSolution", "PoseTarget",
           "Stage", "rotation_vector", "solve_ik", "stages", "walk_start"]

#: A position error of this length weighs as 1 rad of orientation error [m].
LENGTH_SCALE_M = 0.1
#: The weight of a planted foot (a segment's orientation target weighs 1 to 10).
PLANTED_WEIGHT = 1000.0
#: A frame stops when a taken step lowers its cost by less than this fraction of it.
FTOL = 1e-10
_WALK_FTOL = 1e-6  # the walk only picks the branch: the final solve polishes every frame
_CHUNK = 1024  # poses per evaluation: larger temporaries cost more per element than they save
_SPECULATE = 400  # up to this many trials, their Jacobians are computed with them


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


class _Residuals:
    """The residuals of a problem's frames, compiled once: the kinematic tree of the target
    bodies, the coordinate rows of each frame with the fixed coordinates in place, and the
    targets stacked (orientations, then positions)."""

    def __init__(self, problem: IkProblem) -> None:
        self.problem = problem
        bodies = tuple(dict.fromkeys(t.body for t in problem.targets))
        self.tree = compile_tree(problem.model, bodies)
        n = len(problem.targets[0].rotation_weight)
        self.rows = np.zeros((n, len(self.tree.coordinates)))
        for name, values in problem.fixed.items():
            self.rows[:, self.tree.coordinates.index(name)] = values
        self.columns = np.array([self.tree.coordinates.index(v) for v in problem.variables])
        rotated = [(bodies.index(t.body), t.rotation, t.rotation_weight)
                   for t in problem.targets if t.rotation is not None]
        placed = [(bodies.index(t.body), t.position, t.position_weight) for t in problem.targets
                  if t.position is not None and t.position_weight is not None]
        self.rot_body = np.array([b for b, _, _ in rotated], dtype=int)
        self.rot_target = np.swapaxes(np.array([r for _, r, _ in rotated]).reshape(-1, n, 3, 3),
                                      0, 1).swapaxes(-1, -2)
        self.rot_weight = np.array([w for _, _, w in rotated]).reshape(-1, n).T
        self.pos_body = np.array([b for b, _, _ in placed], dtype=int)
        self.pos_target = np.swapaxes(np.array([p for _, p, _ in placed]).reshape(-1, n, 3), 0, 1)
        self.pos_weight = np.array([w for _, _, w in placed]).reshape(-1, n).T

    def __call__(self, frames: np.ndarray, x: np.ndarray, positions: bool = True,
                 cap: float = np.inf) -> np.ndarray:
        """(k, n_res) residuals of the rows ``x`` (k, nv) at ``frames`` (k,); ``positions``
        False: the orientation targets alone; no weight above ``cap``."""
        if len(x) > _CHUNK:
            return np.concatenate([self(frames[i:i + _CHUNK], x[i:i + _CHUNK], positions, cap)
                                   for i in range(0, len(x), _CHUNK)])
        q = self.rows[frames]
        q[:, self.columns] = x
        rot, pos = self.tree.poses(q)
        err = rotation_vector(self.rot_target[frames] @ rot[:, self.rot_body])
        parts = [(np.minimum(self.rot_weight[frames], cap)[..., None] * err).reshape(len(x), -1)]
        if positions and len(self.pos_body):
            err = (pos[:, self.pos_body] - self.pos_target[frames]) / LENGTH_SCALE_M
            w = np.minimum(self.pos_weight[frames], cap)[..., None]
            parts.append((w * err).reshape(len(x), -1))
        return np.concatenate(parts, axis=1)


    def jacobian(self, frames: np.ndarray, x: np.ndarray, positions: bool, cap: float,
                 free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``__call__``'s residuals (k, n_res) and their Jacobian (k, n_res, len(free)) in the
        variables ``free``: an orientation error e moves with the body's angular velocity in
        its own frame through the inverse right Jacobian of SO(3) at e."""
        if len(x) > _CHUNK:
            parts = [self.jacobian(frames[i:i + _CHUNK], x[i:i + _CHUNK], positions, cap, free)
                     for i in range(0, len(x), _CHUNK)]
            return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
        q = self.rows[frames]
        q[:, self.columns] = x
        rot, pos, spin, move = self.tree.jacobians(q, self.columns[free])
        body = rot[:, self.rot_body]
        err = rotation_vector(self.rot_target[frames] @ body)
        w = np.minimum(self.rot_weight[frames], cap)[..., None]
        own = np.swapaxes(body, -1, -2) @ spin[:, self.rot_body]  # (k, t, 3, c)
        theta = np.linalg.norm(err, axis=-1)[..., None, None]
        k = np.zeros(err.shape + (3,))
        k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -err[..., 2], err[..., 1], -err[..., 0]
        k -= np.swapaxes(k, -1, -2)
        big = theta > 1e-4
        safe = np.where(big, theta, 1.0)
        gamma = np.where(big, 1.0 / safe**2 - (1.0 + np.cos(safe)) / (2.0 * safe * np.sin(safe)),
                         1.0 / 12.0 + theta**2 / 720.0)
        inverse = np.eye(3) + 0.5 * k + gamma * (k @ k)
        res = [(w * err).reshape(len(x), -1)]
        jac = [(w[..., None] * (inverse @ own)).reshape(len(x), -1, len(free))]
        if positions and len(self.pos_body):
            wp = np.minimum(self.pos_weight[frames], cap)[..., None] / LENGTH_SCALE_M
            res.append((wp * (pos[:, self.pos_body] - self.pos_target[frames])).reshape(
                len(x), -1))
            jac.append((wp[..., None] * move[:, self.pos_body]).reshape(len(x), -1, len(free)))
        return np.concatenate(res, axis=1), np.concatenate(jac, axis=1)


def _cost(r: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", r, r)


@dataclass(frozen=True, slots=True)
class Stage:
    """Which variables move (nv,) bool, whether the position targets count, the largest
    weight."""

    free: np.ndarray
    positions: bool = True
    cap: float = np.inf
    ftol: float = FTOL


def _held_steps(jtj: np.ndarray, jtr: np.ndarray, xf: np.ndarray, lam: np.ndarray,
                bounds: np.ndarray) -> np.ndarray:
    """Levenberg-Marquardt steps (a, nv) from normal equations ``jtj`` (a, nv, nv), ``jtr``
    (a, nv) at ``xf`` (a, nv) with damping ``lam`` (a,). A variable on a bound (2, nv) that the
    step would push outward is held (its column of the Jacobian zeroed) for this step; the held
    set grows until no step pushes outward."""
    lower, upper = bounds
    eye = np.eye(jtj.shape[-1])
    diag = jtj * eye
    held = np.zeros(xf.shape, dtype=bool)
    for _ in range(xf.shape[1]):
        keep = ~held
        a = jtj * (keep[:, :, None] & keep[:, None, :])
        damp = lam[:, None, None] * (diag * keep[:, None, :] + 1e-9 * eye)
        step = np.linalg.solve(a + damp, -(jtr * keep)[..., None])[..., 0]
        out = ((xf <= lower) & (step < 0)) | ((xf >= upper) & (step > 0))
        if not (out & ~held).any():
            break
        held |= out
    return step


def _ladder(lam: np.ndarray, fresh: np.ndarray, budget: np.ndarray) -> np.ndarray:
    """(a, L) the damping factors each frame tries this round, nan where it tries none: a frame
    whose last trial lowered its cost (``fresh``) tries ``lam``; one whose last trial failed
    tries lam, 10 lam, 100 lam ... up to 1e6 at once (its Jacobian is the same), which is the
    sequence the one-trial-per-iteration method would try, so the answer is the same; at most
    ``budget`` (a,) trials."""
    if fresh.all():
        return lam[:, None].copy()
    ladder = [lam]
    while len(ladder) < max(int(budget.max(initial=0)), 1) and (ladder[-1] * 10.0 <= 1e6).any():
        ladder.append(ladder[-1] * 10.0)
    out = np.array(ladder).T
    k = np.arange(out.shape[1])
    keep = (k < budget[:, None]) & ((k == 0) | (~fresh[:, None] & (out <= 1e6)))
    return np.where(keep, out, np.nan)


def _converged(jtj: np.ndarray, jtr: np.ndarray, xf: np.ndarray, bounds: np.ndarray,
               gain: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
    """(a,) bool: a step that lowered the cost by ``gain`` (a,) from the point of normal
    equations ``jtj``, ``jtr`` at ``xf`` ends the frame if that and the decrease the
    undamped (Gauss-Newton) step would bring by the linear model are below ``tolerance``. A
    damped step is short along the stiff directions' variables, so its small decrease alone
    does not mean that the frame has converged."""
    out = gain <= tolerance
    if out.any():
        d = _held_steps(jtj[out], jtr[out], xf[out], np.full(out.sum(), 1e-9), bounds)
        within = -(2.0 * np.einsum("av,av->a", d, jtr[out])
                   + np.einsum("av,avw,aw->a", d, jtj[out], d))
        out[out] = within <= tolerance[out]
    return out


def _normal_equations(residuals: _Residuals, frames: np.ndarray, points: np.ndarray,
                      stage: Stage) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cost (k,), J^T J (k, nv, nv) and J^T r (k, nv) at ``points`` (k, nv) of ``frames``."""
    r, jac = residuals.jacobian(frames, points, stage.positions, stage.cap,
                                np.flatnonzero(stage.free))
    return _cost(r), np.swapaxes(jac, 1, 2) @ jac, np.einsum("arv,ar->av", jac, r)


def _solve_frames(residuals: _Residuals, frames: np.ndarray, x0: np.ndarray,
                  bounds: np.ndarray, stage: Stage, max_iterations: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Levenberg-Marquardt on each of ``frames`` at once, from ``x0`` (f, nv), the ``stage``'s
    variables moving inside ``bounds`` (2, nv): (x, cost, iterations). Each trial that lowers
    the cost is taken and divides lambda by 10 (down to 1e-9), each that does not multiplies it
    by 10; a frame stops when a taken step is below 1e-9, lowers the cost by less than
    ``stage.ftol`` of it and the undamped step would too (``_converged``), or lambda exceeds
    1e6; an iteration is one trial. The Jacobian is computed
    only where the frame moved; in a small batch it is computed with the trials (``_SPECULATE``:
    the one taken needs it next), in a large one after."""
    x = np.clip(x0, *bounds)
    f, nx = x.shape
    free = np.flatnonzero(stage.free)
    box = bounds[:, free]
    lam = np.full(f, 1e-3)

    cost = np.full(f, np.inf)
    active = np.ones(f, dtype=bool)
    fresh = np.ones(f, dtype=bool)  # the last trial was taken: a ladder of one
    stale = np.ones(f, dtype=bool)  # the normal equations are not those of x
    iterations = np.zeros(f, dtype=int)
    jtj, jtr = np.zeros((f, len(free), len(free))), np.zeros((f, len(free)))
    while active.any():
        idx = np.flatnonzero(active)
        new = idx[stale[idx]]
        if len(new):
            cost[new], jtj[new], jtr[new] = _normal_equations(residuals, frames[new], x[new],
                                                              stage)
        ladder = _ladder(lam[idx], fresh[idx], max_iterations - iterations[idx])
        row, k = np.nonzero(~np.isnan(ladder))
        step = _held_steps(jtj[idx[row]], jtr[idx[row]], x[idx[row]][:, free],
                           ladder[row, k], box)
        trial = x[idx[row]]
        trial[:, free] = np.clip(trial[:, free] + step, *box)
        c_trial = np.full(ladder.shape, np.inf)
        ahead = len(row) <= _SPECULATE
        if ahead:
            c_trial[row, k], jtj_t, jtr_t = _normal_equations(residuals, frames[idx[row]], trial,
                                                              stage)
        else:
            c_trial[row, k] = _cost(residuals(frames[idx[row]], trial, stage.positions,
                                              stage.cap))
        better = c_trial < cost[idx, None]
        first = np.argmax(better, axis=1)
        taken = better[np.arange(len(idx)), first]
        tried = np.where(taken, first + 1, (~np.isnan(ladder)).sum(axis=1))
        iterations[idx] += tried
        index = np.zeros(ladder.shape, dtype=int)
        index[row, k] = np.arange(len(row))
        pick = index[taken, first[taken]]
        moved = idx[taken]
        gain = cost[moved] - c_trial[taken, first[taken]]
        converged = _converged(jtj[moved], jtr[moved], x[moved][:, free], box, gain,
                               stage.ftol * (cost[moved] - gain))
        x[moved], cost[moved] = trial[pick], c_trial[taken, first[taken]]
        if ahead:
            jtj[moved], jtr[moved] = jtj_t[pick], jtr_t[pick]
        stale[moved] = not ahead
        lam[moved] = np.maximum(ladder[taken, first[taken]] / 10.0, 1e-9)
        lam[idx[~taken]] = ladder[~taken, tried[~taken] - 1] * 10.0
        fresh[idx] = taken
        small = np.zeros(len(idx), dtype=bool)
        small[taken] = (np.max(np.abs(step[pick]), axis=1) < 1e-9) | converged
        active[idx[small | (lam[idx] > 1e6) | (iterations[idx] >= max_iterations)]] = False
    return x, cost, iterations


def _staged(residuals: _Residuals, frames: np.ndarray, x: np.ndarray, bounds: np.ndarray,
            max_iterations: int) -> np.ndarray:
    """``frames`` solved at once from ``x`` (f, nv) in stages: the orientations alone; the
    root translations alone; then everything, the weights capped at 10, 100, then as given
    (a penalty continuation: the stiff planted-foot targets do not stall the first steps)."""
    for stage in stages(residuals.problem):
        x, _, _ = _solve_frames(residuals, frames, x, bounds, stage, max_iterations)
    return x


def stages(problem: IkProblem) -> tuple[Stage, ...]:
    """The stages of ``_staged``: the orientations alone, the root joint's translations alone,
    then every variable with the weights capped at 10, 100 and as given."""
    coords = problem.model.coordinates
    every = np.ones(len(problem.variables), dtype=bool)
    root = np.array([not coords[v].rotational and coords[v].joint == coords[
        problem.variables[0]].joint for v in problem.variables])
    return (Stage(every, positions=False), Stage(root),
            *(Stage(every, cap=c) for c in (10.0, 100.0, np.inf)))


def walk_start(problem: IkProblem, frames: np.ndarray) -> int:
    """The index in ``frames`` of the frame a walk starts from: the one whose initial guess
    is nearest the model's neutral pose (least summed |angle| of the rotational
    coordinates)."""
    coords = problem.model.coordinates
    rotational = np.array([coords[v].rotational for v in problem.variables])
    return int(np.argmin(np.abs(problem.initial[frames][:, rotational]).sum(axis=1)))


def _walked(residuals: _Residuals, frames: np.ndarray, bounds: np.ndarray, max_iterations: int
            ) -> np.ndarray:
    """``frames`` solved along the motion: the one nearest the model's neutral pose staged,
    then each neighbour from the ones before it, forward and backward in time. Walking keeps
    the planted feet on the branch where they are planted as the model's ranges bind
    (Rajagopal's ankle stops at 30 deg of dorsiflexion, short of the seated posture)."""
    problem = residuals.problem
    every = np.ones(len(problem.variables), dtype=bool)
    start = problem.initial[frames]
    first = walk_start(problem, frames)
    out = np.empty_like(start)
    out[first] = _staged(residuals, frames[first:first + 1], start[first:first + 1], bounds,
                         max_iterations)[0]
    # forward and backward in time at once (the frames of one solve are independent)
    after, before = list(range(first + 1, len(frames))), list(range(first - 1, -1, -1))
    for k in range(max(len(after), len(before))):
        at = np.array([chain[k] for chain in (after, before) if k < len(chain)], dtype=int)
        # each from the line through the two frames before it (from the one before, next
        # to the first frame)
        back = np.where(at > first, -1, 1)
        previous = out[at + back]
        twice = np.clip(at + 2 * back, 0, len(frames) - 1)
        far = np.where(((at + 2 * back - first) * back > 0)[:, None], previous, out[twice])
        guess = 2.0 * previous - far
        out[at] = _solve_frames(residuals, frames[at], guess, bounds,
                                Stage(every, ftol=_WALK_FTOL), max_iterations)[0]
    return out


def solve_ik(problem: IkProblem, stride: int = 10, max_iterations: int = 60) -> IkSolution:
    """Solve every ``stride``-th frame (``_staged`` from its guess and ``_walked``, the better
    of the two), then every frame at once from the linear interpolation of those solutions."""
    coords = problem.model.coordinates
    residuals = _Residuals(problem)
    bounds = np.array([[coords[v].lower for v in problem.variables],
                       [coords[v].upper for v in problem.variables]])
    n = len(problem.targets[0].rotation_weight)
    coarse = np.unique(np.r_[np.arange(0, n, stride), n - 1])
    # two ways to the coarse frames; each frame keeps the one of lower cost
    candidates = (_staged(residuals, coarse, problem.initial[coarse], bounds, max_iterations),
                  _walked(residuals, coarse, bounds, max_iterations))
    costs = [_cost(residuals(coarse, c)) for c in candidates]
    x = np.where((costs[0] <= costs[1])[:, None], *candidates)
    guess = np.column_stack([np.interp(np.arange(n), coarse, x[:, i])
                             for i in range(len(problem.variables))])
    values, cost, iterations = _solve_frames(residuals, np.arange(n), guess, bounds,
                                             Stage(np.ones(len(problem.variables), bool)),
                                             max_iterations)
    return IkSolution(problem.variables, values, cost, iterations)
