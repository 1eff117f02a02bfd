"""Forward kinematics of an ``OsimModel``, batched: body poses in OpenSim's ground frame.

A joint places its child body C in its parent P as ``X_PC = X_PF X_FM(q) X_CM^-1``, with F and M
the joint frames; ``X_FM``'s rotation is the body-fixed sequence of its rotation axes (each
turned by its function of the coordinates) and its origin the sum of the translation axes
(expressed in F) times their functions, as OpenSim's ``CustomJoint`` (Simbody's
``MobilizedBody::FunctionBased``) defines it. Ground: x forward, y up, z right [m]. Poses are
(rotation (n, 3, 3), origin (n, 3)) pairs; ``body_poses`` returns them as (n, 4, 4).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from exotraj.export.opensim.model import Joint, OsimModel

__all__ = ["body_poses", "joint_transform"]

Pose = tuple[np.ndarray, np.ndarray]


def _rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations by ``angle`` (n,) [rad] about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def joint_transform(joint: Joint, q: Mapping[str, np.ndarray], n: int) -> Pose:
    """Pose (R (n, 3, 3), p (n, 3)) of the child body in the parent body for coordinates ``q``
    (name -> (n,)); a coordinate missing from ``q`` is 0."""
    rot: np.ndarray | None = None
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


def body_poses(model: OsimModel, q: Mapping[str, np.ndarray], bodies: Iterable[str]
               ) -> dict[str, np.ndarray]:
    """(n, 4, 4) poses in ground of ``bodies`` for coordinates ``q`` (name -> (n,) values,
    [rad] or [m]); each joint on the way is evaluated once."""
    n = len(next(iter(q.values())))
    cache: dict[str, Pose] = {"ground": (np.broadcast_to(np.eye(3), (n, 3, 3)), np.zeros((n, 3)))}

    def pose(name: str) -> Pose:
        if name not in cache:
            joint = model.joints[name]
            r_parent, p_parent = pose(joint.parent)
            r, p = joint_transform(joint, q, n)
            cache[name] = (r_parent @ r, p_parent + np.einsum("nij,nj->ni", r_parent, p))
        return cache[name]

    out = {}
    for b in bodies:
        r, p = pose(b)
        x = np.zeros((n, 4, 4))
        x[:, :3, :3], x[:, :3, 3], x[:, 3, 3] = r, p, 1.0
        out[b] = x
    return out
