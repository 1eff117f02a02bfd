"""The motion fit's solver against an independent one: scipy's least squares on residuals built
from the test-only forward kinematics (``osim_fk``) and scipy's rotations.

A small problem of the fit's shape on gait2392 (18 coordinates: the pelvis' six, each leg's hip,
knee, ankle and subtalar; targets on the pelvis, thighs, shanks and feet with the fit's weights,
the feet also placed at a weight of ``PLANTED_WEIGHT``), at three frames (each solved on its own:
``stride=1``) whose targets are the poses of known coordinates turned and shifted by seeded
noise, so the minimum has a nonzero residual as the real fit's has. ``solve_ik``'s cost must be
the independent residuals' and scipy started at the answer must stay there: cost to 1e-9
(relative), coordinates within ``X_TOL``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from exotraj.export.opensim.kinematics import compile_tree
from exotraj.export.opensim.model import load_osim_model
from exotraj.export.opensim.solve import (
    LENGTH_SCALE_M,
    PLANTED_WEIGHT,
    IkProblem,
    PoseTarget,
    solve_ik,
)
from tests.export.opensim import osim_fk

#: The solver stops on a relative cost decrease of 1e-10 (solve.FTOL, the undamped step's
#: too); that leaves this problem's coordinates within 2e-7 of scipy's minimum (measured),
#: asserted with a margin [rad or m].
X_TOL = 1e-5
N = 3
VARIABLES = ("pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty",
             "pelvis_tz") + tuple(f"{c}{s}" for s in ("_r", "_l") for c in (
                 "hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle",
                 "subtalar_angle"))
WEIGHTS = {"pelvis": 10.0, "femur_r": 3.0, "femur_l": 3.0, "tibia_r": 1.0, "tibia_l": 1.0,
           "calcn_r": PLANTED_WEIGHT, "calcn_l": PLANTED_WEIGHT}


def _truth(rng: np.random.Generator) -> np.ndarray:
    """(N, 18) coordinates well inside gait2392's ranges: a crouch with some twist."""
    base = np.array([0.1, 0.02, 0.05, 0.0, 0.85, 0.0, 0.5, 0.05, 0.05, -0.7, 0.2, 0.0,
                     0.4, -0.05, -0.05, -0.6, 0.15, 0.0])
    return base + rng.normal(0.0, 0.05, (N, len(VARIABLES)))


def _problem():
    rng = np.random.default_rng(20)
    model, fk = load_osim_model("gait2392"), osim_fk.load("gait2392")
    truth = _truth(rng)
    default = {c: fk.coordinates[c]["default"] for c in fk.coordinates}
    targets = []
    for body, w in WEIGHTS.items():
        poses = np.array([fk.pose(body, default | dict(zip(VARIABLES, q, strict=True)))
                          for q in truth])
        noise = Rotation.from_rotvec(rng.normal(0.0, 0.05, (N, 3))).as_matrix()
        if body.startswith("calcn"):
            shift = rng.normal(0.0, 0.01, (N, 3))
            targets.append(PoseTarget(body, poses[:, :3, :3] @ noise, np.full(N, w),
                                      poses[:, :3, 3] + shift, np.full(N, w)))
        else:
            targets.append(PoseTarget(body, poses[:, :3, :3] @ noise, np.full(N, w)))
    fixed = {c.name: np.full(N, c.default) for c in model.coordinates.values()
             if c.name not in VARIABLES}
    initial = truth + rng.normal(0.0, 0.05, truth.shape)
    return IkProblem(model, VARIABLES, fixed, tuple(targets), initial), fk, default


def _independent_residuals(fk, default, targets, frame: int, x: np.ndarray) -> np.ndarray:
    q = default | dict(zip(VARIABLES, x, strict=True))
    parts = []
    for t in targets:
        pose = fk.pose(t.body, q)
        turn = Rotation.from_matrix(t.rotation[frame].T @ pose[:3, :3]).as_rotvec()
        parts.append(t.rotation_weight[frame] * turn)
        if t.position is not None:
            parts.append(t.position_weight[frame] * (pose[:3, 3] - t.position[frame])
                         / LENGTH_SCALE_M)
    return np.concatenate(parts)


@pytest.fixture(scope="module")
def solved():
    problem, fk, default = _problem()
    return problem, fk, default, solve_ik(problem, stride=1)


def test_the_cost_is_the_independent_residuals_cost(solved) -> None:
    problem, fk, default, solution = solved
    for k in range(N):
        r = _independent_residuals(fk, default, problem.targets, k, solution.values[k])
        assert solution.cost[k] == pytest.approx(r @ r, rel=1e-9)
        assert solution.cost[k] > 0.1  # a nonzero residual: the noise cannot be fitted


def test_scipy_least_squares_finds_the_same_minimum(solved) -> None:
    """Started at the answer, scipy's trust-region least squares (tight tolerances) stays
    there: the answer is a minimum."""
    problem, fk, default, solution = solved
    coords = problem.model.coordinates
    bounds = ([coords[v].lower for v in VARIABLES], [coords[v].upper for v in VARIABLES])
    for k in range(N):
        fun = lambda x, k=k: _independent_residuals(fk, default, problem.targets, k, x)  # noqa: E731
        ref = least_squares(fun, solution.values[k], bounds=bounds, xtol=1e-12, ftol=1e-14,
                            gtol=1e-12, diff_step=1e-7)
        assert 2.0 * ref.cost == pytest.approx(solution.cost[k], rel=1e-9)
        np.testing.assert_allclose(solution.values[k], ref.x, atol=X_TOL)


def test_the_analytic_jacobian_is_the_independent_finite_difference() -> None:
    """The bodies' angular and origin velocities per unit coordinate rate
    (``KinematicTree.jacobians``) against central differences of ``osim_fk``'s poses, at
    seeded coordinates inside the ranges, on both stock models."""
    rng = np.random.default_rng(7)
    bodies = ("pelvis", "femur_r", "tibia_r", "calcn_r", "tibia_l", "calcn_l")
    for name in ("gait2392", "rajagopal"):
        model, fk = load_osim_model(name), osim_fk.load(name)
        tree = compile_tree(model, bodies)
        q = np.array([[rng.uniform(max(c.lower, -1.2), min(c.upper, 1.2))
                       for c in model.coordinates.values()]])
        columns = np.array([tree.coordinates.index(v) for v in VARIABLES])
        _, _, spin, move = tree.jacobians(q, columns)
        h = 1e-6
        for i, c in enumerate(columns):
            plus, minus = q[0].copy(), q[0].copy()
            plus[c] += h
            minus[c] -= h
            for b, body in enumerate(bodies):
                hi = fk.pose(body, dict(zip(tree.coordinates, plus, strict=True)))
                lo = fk.pose(body, dict(zip(tree.coordinates, minus, strict=True)))
                turn = Rotation.from_matrix(hi[:3, :3] @ lo[:3, :3].T).as_rotvec() / (2 * h)
                np.testing.assert_allclose(spin[0, b, :, i], turn, atol=1e-7)
                np.testing.assert_allclose(move[0, b, :, i], (hi[:3, 3] - lo[:3, 3]) / (2 * h),
                                           atol=1e-7)
