"""Forward kinematics of an ``OsimModel``, batched: body poses in OpenSim's ground frame.

A joint places its child body C in its parent P as ``X_PC = X_PF X_FM(q) X_CM^-1``, with F and M
the joint frames; ``X_FM``'s rotation is the body-fixed sequence of its rotation axes (each
turned by its function of the coordinates) and its origin the sum of the translation axes
(expressed in F) times their functions, as OpenSim's ``CustomJoint`` (Simbody's
``MobilizedBody::FunctionBased``) defines it. Ground: x forward, y up, z right [m].

``KinematicTree`` is that chain compiled once for a set of bodies, so that one evaluation is a
few dozen numpy operations whatever the number of joints and axes: the functions of all axes
are evaluated together (as cubic pieces, ``Function.pieces``), all rotation matrices in one
Rodrigues formula, all translations in one product, and the constants of consecutive joints are
merged: the M frame of a joint is placed from its parent's M frame by the constant
``X_CM^-1(parent) X_PF`` times ``X_FM(q)``, a body by its M frame times its ``X_CM^-1``.
``KinematicTree.jacobians`` gives the bodies' velocities per coordinate from the same pass
(the analytic Jacobian of the motion fit).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from exotraj.export.opensim.model import OsimModel

__all__ = ["KinematicTree", "body_poses", "compile_tree"]

_SMALL = 64  # up to this many poses, stacked 3x3 products are faster than the expanded form


def _cross(axis: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                     [-axis[1], axis[0], 0.0]])


def _rodrigues(axis: np.ndarray, angle: float) -> np.ndarray:
    k = _cross(axis)
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


@dataclass(frozen=True, slots=True)
class _JointStep:
    """One joint, its M frame placed from its ``parent``'s (index into the tree's joints, -1:
    ground) by ``offset`` (4x4) then its rotations (an int: that turning axis of the tree; an
    array: a constant rotation) and its translation (row ``index`` of the tree's translations)."""

    parent: int
    offset: np.ndarray
    rotations: tuple[int | np.ndarray, ...]
    index: int
    moves: tuple[tuple[int, np.ndarray], ...]  # (function, axis in F) of its translations


@dataclass(frozen=True, slots=True)
class KinematicTree:
    """The compiled chain to ``bodies``; ``coordinates``: the columns of the coordinate matrix
    it takes (the model's, in order). See the module docstring."""

    coordinates: tuple[str, ...]
    bodies: tuple[str, ...]
    columns: np.ndarray  # (a,) the coordinate of each non-constant axis function
    knots: np.ndarray  # (a, k) padded with +inf
    table: np.ndarray  # (a, k + 1, 5) cubic pieces (Function.pieces)
    turning: np.ndarray  # (b,) the functions that turn
    cross: np.ndarray  # (b, 3, 3) their axes' cross-product matrices
    cross2: np.ndarray  # (b, 3, 3) their squares
    cross_both: np.ndarray  # (b, 3, 6) both side by side
    moving: np.ndarray  # (t,) the functions that translate
    translation: np.ndarray  # (t, 3 j) their axes, into each joint's 3 columns
    constant: np.ndarray  # (j, 3) the constant part of each joint's translation
    steps: tuple[_JointStep, ...]
    body_joint: np.ndarray  # (nb,) the joint of each body (-1: ground)
    body_inverse: np.ndarray  # (nb, 4, 4) each body's X_CM^-1
    turn_axes: np.ndarray  # (b, 3) the turning functions' axes
    rotates: np.ndarray  # (a,) bool: the function turns (else it translates)
    ancestry: np.ndarray  # (nb, a) bool: the function is on the body's chain

    def poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rotations (n, nb, 3, 3) and origins (n, nb, 3) [m] in ground of the bodies, for
        coordinate rows ``q`` (n, len(coordinates)) [rad] or [m]."""
        rot, pos, _ = self._evaluate(q, record=False)
        return rot, pos

    def jacobians(self, q: np.ndarray, columns: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``poses`` and the bodies' angular (n, nb, 3, c) [rad/unit] and origin (n, nb, 3, c)
        [m/unit] velocities in ground per unit rate of the coordinates ``columns`` (c,): each
        axis its function's slope times its direction in ground (a rotation about the M
        frame's origin moves a body's origin by the cross product)."""
        rot, pos, (direction, origin, slope) = self._evaluate(q, record=True)
        scale = slope[:, None, :, None] * self.ancestry[None, :, :, None]  # (n, nb, a, 1)
        spin = np.where(self.rotates[:, None], direction[:, None] * scale, 0.0)
        lever = pos[:, :, None] - origin[:, None]  # (n, nb, a, 3)
        move = np.where(self.rotates[:, None], np.cross(spin, lever), direction[:, None] * scale)
        incidence = (self.columns[:, None] == columns[None]).astype(float)  # (a, c)
        return (rot, pos, np.swapaxes(spin, -1, -2) @ incidence,
                np.swapaxes(move, -1, -2) @ incidence)

    def _evaluate(self, q: np.ndarray, record: bool
                  ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
        n = len(q)
        x = q[:, self.columns]
        piece = self.table[np.arange(len(self.columns)), (x[..., None] >= self.knots).sum(-1)]
        h = x - piece[..., 0]
        value = piece[..., 1] + h * (piece[..., 2] + h * (piece[..., 3] + h * piece[..., 4]))
        angle = value[:, self.turning]
        sin, versin = np.sin(angle)[..., None, None], (1.0 - np.cos(angle))[..., None, None]
        if n <= _SMALL:
            turns = np.eye(3) + sin * self.cross + versin * self.cross2
        shift = (value[:, self.moving] @ self.translation).reshape(n, -1, 3) + self.constant
        if record:  # each function's axis in ground and the origin it turns about
            direction, origin = np.zeros((n, x.shape[1], 3)), np.zeros((n, x.shape[1], 3))
        frames: list[tuple[np.ndarray, np.ndarray]] = []
        for step in self.steps:
            g_rot, g_pos = step.offset[:3, :3], step.offset[:3, 3]
            if step.parent < 0:
                rot, pos = np.broadcast_to(g_rot, (n, 3, 3)), np.broadcast_to(g_pos, (n, 3))
            else:
                r_parent, p_parent = frames[step.parent]
                rot, pos = _right(r_parent, g_rot), p_parent + r_parent @ g_pos
            pos = pos + (rot @ shift[:, step.index, :, None])[..., 0]
            if record:
                for a, axis in step.moves:
                    direction[:, a] = rot @ axis
            for r in step.rotations:
                if not isinstance(r, int):
                    rot = _right(rot, r)
                    continue
                if record:
                    direction[:, self.turning[r]] = rot @ self.turn_axes[r]
                    origin[:, self.turning[r]] = pos
                if n <= _SMALL:
                    rot = rot @ turns[:, r]
                else:  # R (I + s K + (1 - c) K^2), the products with the constant K's at once
                    both = _right(rot, self.cross_both[r])
                    rot = rot + sin[:, r] * both[..., :3] + versin[:, r] * both[..., 3:]
            frames.append((rot, pos))
        identity = (np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3)))
        out_r, out_p = [], []
        for j, inverse in zip(self.body_joint, self.body_inverse, strict=True):
            rot, pos = frames[j] if j >= 0 else identity
            out_r.append(_right(rot, inverse[:3, :3]))
            out_p.append(pos + rot @ inverse[:3, 3])
        if not record:
            return np.stack(out_r, axis=1), np.stack(out_p, axis=1), ()
        slope = piece[..., 2] + h * (2.0 * piece[..., 3] + 3.0 * h * piece[..., 4])
        return np.stack(out_r, axis=1), np.stack(out_p, axis=1), (direction, origin, slope)


def _right(rot: np.ndarray, constant: np.ndarray) -> np.ndarray:
    """``rot`` (n, 3, 3) times a constant (3, k) as one matrix product (n 3x3 products are
    slower)."""
    if len(rot) <= _SMALL:
        return rot @ constant
    return (np.ascontiguousarray(rot).reshape(-1, 3) @ constant).reshape(len(rot), 3, -1)


def _chain(model: OsimModel, bodies: Iterable[str]) -> list[str]:
    """The joints (by child body) that place ``bodies``, parents first."""
    order: list[str] = []

    def visit(body: str) -> None:
        if body != "ground" and body not in order:
            visit(model.joints[body].parent)
            order.append(body)

    for b in bodies:
        visit(b)
    return order


def compile_tree(model: OsimModel, bodies: Iterable[str]) -> KinematicTree:
    """``model``'s chain to ``bodies`` (``"ground"`` allowed), compiled (module docstring)."""
    bodies = tuple(bodies)
    coordinates = tuple(model.coordinates)
    chain = _chain(model, bodies)
    columns: list[int] = []
    pieces: list[tuple[np.ndarray, np.ndarray]] = []
    turning: list[int] = []
    cross: list[np.ndarray] = []
    moving: list[int] = []
    axes: list[tuple[int, np.ndarray]] = []
    owner: list[int] = []  # the joint of each function
    constant = np.zeros((len(chain), 3))
    steps: list[_JointStep] = []
    for j, body in enumerate(chain):
        joint = model.joints[body]
        rotations: list[int | np.ndarray] = []
        for ax in joint.axes:
            coordinate = ax.coordinates[0] if ax.coordinates else None
            if coordinate in coordinates and ax.function.kind != "constant":
                owner.append(j)
                columns.append(coordinates.index(coordinate))
                pieces.append(ax.function.pieces())
                if ax.rotation:
                    rotations.append(len(turning))
                    turning.append(len(columns) - 1)
                    cross.append(_cross(ax.axis))
                else:
                    moving.append(len(columns) - 1)
                    axes.append((j, ax.axis))
                continue
            value = float(ax.function(np.zeros(1))[0])  # a missing coordinate is 0
            if ax.rotation and value != 0.0:
                rotations.append(_rodrigues(ax.axis, value))
            elif not ax.rotation:
                constant[j] += value * ax.axis
        parent = model.joints[joint.parent].child_inverse if joint.parent != "ground" \
            else np.eye(4)
        moves = tuple((a, axis) for a, (i, axis) in zip(moving, axes, strict=True) if i == j)
        steps.append(_JointStep(chain.index(joint.parent) if joint.parent != "ground" else -1,
                                parent @ joint.parent_offset, tuple(rotations), j, moves))
    k = max((len(kn) for kn, _ in pieces), default=0)
    knots = np.full((len(pieces), k), np.inf)
    table = np.zeros((len(pieces), k + 1, 5))
    for i, (kn, tab) in enumerate(pieces):
        knots[i, :len(kn)], table[i, :len(tab)] = kn, tab
    translation = np.zeros((len(axes), 3 * len(chain)))
    for i, (j, axis) in enumerate(axes):
        translation[i, 3 * j:3 * j + 3] = axis
    body_joint = np.array([chain.index(b) if b != "ground" else -1 for b in bodies], dtype=int)
    body_inverse = np.array([model.joints[b].child_inverse if b != "ground" else np.eye(4)
                             for b in bodies]).reshape(len(bodies), 4, 4)
    cross_matrices = np.array(cross).reshape(-1, 3, 3)
    ancestry = np.zeros((len(bodies), len(columns)), dtype=bool)
    for b, j in enumerate(body_joint):
        while j >= 0:
            ancestry[b] |= np.array(owner, dtype=int) == j
            j = steps[j].parent
    rotates = np.zeros(len(columns), dtype=bool)
    rotates[turning] = True
    return KinematicTree(coordinates, bodies, np.array(columns, dtype=int), knots, table,
                         np.array(turning, dtype=int), cross_matrices,
                         cross_matrices @ cross_matrices,
                         np.concatenate([cross_matrices, cross_matrices @ cross_matrices], axis=2),
                         np.array(moving, dtype=int), translation, constant, tuple(steps),
                         body_joint, body_inverse, cross_matrices[:, [2, 0, 1], [1, 2, 0]],
                         rotates, ancestry)


def body_poses(model: OsimModel, q: Mapping[str, np.ndarray], bodies: Iterable[str]
               ) -> dict[str, np.ndarray]:
    """(n, 4, 4) poses in ground of ``bodies`` for coordinates ``q`` (name -> (n,) values,
    [rad] or [m]; a coordinate missing from ``q`` is 0)."""
    tree = compile_tree(model, bodies)
    n = len(next(iter(q.values())))
    matrix = np.column_stack([np.broadcast_to(np.asarray(q.get(c, 0.0), dtype=float), (n,))
                              for c in tree.coordinates])
    rot, pos = tree.poses(matrix)
    out = {}
    for i, b in enumerate(tree.bodies):
        x = np.zeros((n, 4, 4))
        x[:, :3, :3], x[:, :3, 3], x[:, 3, 3] = rot[:, i], pos[:, i], 1.0
        out[b] = x
    return out
