"""The OpenSim motion fit (``exotraj.export.opensim.motion.fit_motion``), new solver beside old.

    python benchmarks/bench_ik.py [--exercise NAME ...] [--model gait2392|rajagopal] [--cache]

New: ``solve.solve_ik`` (compiled kinematic tree, Jacobian reused where a frame did not move,
the failed-trial damping ladder in one batch, relative cost-decrease stop ``FTOL``). Old: a
faithful copy, below, of the solver and forward kinematics before that change (one
``joint_transform`` per joint per evaluation, a Jacobian per trial, stop only on a step below
1e-9 or lambda above 1e6), run through the same ``fit_motion`` (its ``solve_ik`` swapped). Both in
the same process: CPU seconds, their ratio, the largest coordinate difference [rad or m] and
the report fields. ``--cache`` takes the plans from the test cache (tests/cache.py) instead of
planning them.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from unittest import mock

import numpy as np

from exotraj.export.opensim import motion as motion_module
from exotraj.export.opensim.files import DEFAULT_OSIM_MODEL, motion_of_plan
from exotraj.export.opensim.model import Joint, OsimModel, load_osim_model
from exotraj.export.opensim.solve import (
    LENGTH_SCALE_M,
    IkProblem,
    IkSolution,
    Stage,
    rotation_vector,
    stages,
    walk_start,
)

_STEP = 1e-6


def _rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def old_joint_transform(joint: Joint, q: Mapping[str, np.ndarray], n: int):
    rot = None
    pos = np.zeros((n, 3))
    zero = np.zeros(n)
    for ax in joint.axes:
        value = ax.function(q.get(ax.coordinates[0], zero) if ax.coordinates else zero)
        if ax.rotation:
            if np.any(value != 0.0):
                r = _rotations(ax.axis, value)
                rot = r if rot is None else rot @ r
        else:
            pos += value[:, None] * ax.axis
    f_rot, f_pos = joint.parent_offset[:3, :3], joint.parent_offset[:3, 3]
    inv = joint.child_inverse
    r_fc = np.broadcast_to(inv[:3, :3], (n, 3, 3)) if rot is None else rot @ inv[:3, :3]
    p_fc = pos + (inv[:3, 3] if rot is None else rot @ inv[:3, 3])
    return f_rot @ r_fc, p_fc @ f_rot.T + f_pos


def old_body_poses(model: OsimModel, q: Mapping[str, np.ndarray], bodies: Iterable[str]):
    n = len(next(iter(q.values())))
    cache = {"ground": (np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3)))}

    def pose(name):
        if name not in cache:
            joint = model.joints[name]
            r_parent, p_parent = pose(joint.parent)
            r, p = old_joint_transform(joint, q, n)
            cache[name] = (r_parent @ r, p_parent + np.einsum("nij,nj->ni", r_parent, p))
        return cache[name]

    out = {}
    for b in bodies:
        r, p = pose(b)
        x = np.zeros((n, 4, 4))
        x[:, :3, :3], x[:, :3, 3], x[:, 3, 3] = r, p, 1.0
        out[b] = x
    return out


def old_residuals(problem, frames, x, positions=True, cap=np.inf):
    f, m, _ = x.shape
    q = {name: np.repeat(values[frames], m) for name, values in problem.fixed.items()}
    q |= {name: x[:, :, i].reshape(-1) for i, name in enumerate(problem.variables)}
    poses = old_body_poses(problem.model, q, {t.body for t in problem.targets})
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


def _cost(r):
    return np.einsum("...i,...i->...", r, r)


def _step(jac, res, lam, eye):
    jtj = np.swapaxes(jac, 1, 2) @ jac
    jtr = np.einsum("arv,ar->av", jac, res)
    damp = lam[:, None, None] * (jtj * eye + 1e-9 * eye)
    return np.linalg.solve(jtj + damp, -jtr[..., None])[..., 0]


def old_solve_frames(problem, frames, x0, bounds, stage, max_iterations):
    lower, upper = bounds
    x = np.clip(x0, lower, upper)
    f = x.shape[0]
    free = np.flatnonzero(stage.free)
    nv = len(free)
    lam = np.full(f, 1e-3)
    weights = (stage.positions, stage.cap)
    cost = _cost(old_residuals(problem, frames, x[:, None], *weights)[:, 0])
    active = np.ones(f, dtype=bool)
    iterations = np.zeros(f, dtype=int)
    eye = np.eye(nv)
    for _ in range(max_iterations):
        idx = np.flatnonzero(active)
        if not len(idx):
            break
        steps = np.zeros((nv + 1, x.shape[1]))
        steps[1 + np.arange(nv), free] = _STEP
        res = old_residuals(problem, frames[idx], x[idx, None] + steps[None], *weights)
        jac = np.swapaxes((res[:, 1:] - res[:, :1]) / _STEP, 1, 2)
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
        c_trial = _cost(old_residuals(problem, frames[idx], trial[:, None], *weights)[:, 0])
        better = c_trial < cost[idx]
        moved = idx[better]
        x[moved], cost[moved] = trial[better], c_trial[better]
        lam[moved] = np.maximum(lam[moved] / 10.0, 1e-9)
        lam[idx[~better]] *= 10.0
        iterations[idx] += 1
        done = (better & (np.max(np.abs(step), axis=1) < 1e-9)) | (lam[idx] > 1e6)
        active[idx[done]] = False
    return x, cost, iterations


def old_staged(problem, frames, x, bounds, max_iterations):
    for stage in stages(problem):  # the stages are unchanged: shared with today's solver
        x, _, _ = old_solve_frames(problem, frames, x, bounds, stage, max_iterations)
    return x


def old_walked(problem, frames, bounds, max_iterations):
    every = np.ones(len(problem.variables), dtype=bool)
    start = problem.initial[frames]
    first = walk_start(problem, frames)  # shared with today's solver
    out = np.empty_like(start)
    out[first] = old_staged(problem, frames[first:first + 1], start[first:first + 1], bounds,
                            max_iterations)[0]
    for order in (range(first + 1, len(frames)), range(first - 1, -1, -1)):
        previous = out[first]
        for j in order:
            x, _, _ = old_solve_frames(problem, frames[j:j + 1], previous[None], bounds,
                                       Stage(every), max_iterations)
            out[j] = previous = x[0]
    return out


def old_solve_ik(problem: IkProblem, stride: int = 10, max_iterations: int = 60) -> IkSolution:
    coords = problem.model.coordinates
    bounds = np.array([[coords[v].lower for v in problem.variables],
                       [coords[v].upper for v in problem.variables]])
    n = len(problem.targets[0].rotation_weight)
    coarse = np.unique(np.r_[np.arange(0, n, stride), n - 1])
    candidates = (old_staged(problem, coarse, problem.initial[coarse], bounds, max_iterations),
                  old_walked(problem, coarse, bounds, max_iterations))
    costs = [_cost(old_residuals(problem, coarse, c[:, None])[:, 0]) for c in candidates]
    x = np.where((costs[0] <= costs[1])[:, None], *candidates)
    guess = np.column_stack([np.interp(np.arange(n), coarse, x[:, i])
                             for i in range(len(problem.variables))])
    values, cost, iterations = old_solve_frames(problem, np.arange(n), guess, bounds,
                                                Stage(np.ones(len(problem.variables), bool)),
                                                max_iterations)
    return IkSolution(problem.variables, values, cost, iterations)


def _plan(exercise: str, cached: bool):
    if cached:  # the repository's test cache, wherever the script is run from
        sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
        from tests import cache
        return cache.plan(exercise)
    from exotraj.model import Exoskeleton
    from exotraj.protocol import load_exercise
    from exotraj.reference.plan import patient_for, plan_protocol
    protocol = load_exercise(exercise)
    return plan_protocol(protocol, patient_for(protocol), Exoskeleton())


def _timed(motion, model, old: bool):
    start = time.process_time()
    if old:
        with mock.patch.object(motion_module, "solve_ik", old_solve_ik):
            fitted = motion_module.fit_motion(motion, model)
    else:
        fitted = motion_module.fit_motion(motion, model)
    return time.process_time() - start, fitted


def _shift(report) -> dict[str, float]:
    return {s: m["max_shift_m"] for s, m in report["planted_foot_motion"].items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--exercise", nargs="+",
                        default=["weight_shift", "sit_to_stand", "step_machine"])
    parser.add_argument("--model", default=DEFAULT_OSIM_MODEL)
    parser.add_argument("--cache", action="store_true", help="plans from tests/cache.py")
    args = parser.parse_args()
    model = load_osim_model(args.model)
    print(f"{'exercise':14s} {'frames':>6s} {'old CPU s':>9s} {'new CPU s':>9s} {'ratio':>6s} "
          f"{'max |dq|':>9s} {'old cost':>10s} {'new cost':>10s}  foot shift old/new [mm]")
    for exercise in args.exercise:
        motion = motion_of_plan(_plan(exercise, args.cache))
        t_old, old = _timed(motion, model, old=True)
        t_new, new = _timed(motion, model, old=False)
        dq = max(float(np.max(np.abs(old.coordinates[c] - new.coordinates[c])))
                 for c in old.coordinates)
        shifts = " ".join(f"{s}={1e3 * a:.3f}/{1e3 * _shift(new.report)[s]:.3f}"
                          for s, a in _shift(old.report).items())
        print(f"{exercise:14s} {len(motion.time_s):6d} {t_old:9.2f} {t_new:9.2f} "
              f"{t_old / t_new:6.2f} {dq:9.2e} {old.report['max_ik_cost']:10.6f} "
              f"{new.report['max_ik_cost']:10.6f}  {shifts}", flush=True)


if __name__ == "__main__":
    main()
