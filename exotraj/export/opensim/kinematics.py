"""Forward kinematics of an ``OsimModel``, batched: body poses in OpenSim's ground frame.

A joint places its child body C in its parent P as ``X_PC = X_PF X_FM(q) X_CM^-1``, with F and M
the joint frames; ``X_FM``'s rotation is the body-fixed sequence of its rotation axes (each
turned by its function of the coordinates) and its origin the sum of the translation axes
(expressed in F) times their functions, as OpenSim's ``CustomJoint`` (Simbody's
``MobilizedBody::FunctionBased``) defines it. Ground: x forward, y up, z right [m].
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from exotraj.export.opensim.model import Joint, OsimModel

__all__ = ["body_poses", "chain_to"]


def _rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(n, 3, 3) rotations by ``angle`` (n,) [rad] about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def joint_transform(joint: Joint, q: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    """(n, 4, 4) pose of the child body in the parent body for coordinates ``q`` (name ->
    (n,)); a coordinate missing from ``q`` is 0."""
    x_fm = np.tile(np.eye(4), (n, 1, 1))
    zero = np.zeros(n)
    for ax in joint.axes:
        arg = q.get(ax.coordinates[0], zero) if ax.coordinates else zero
        value = ax.function(arg)
        if ax.rotation:
            x_fm[:, :3, :3] = x_fm[:, :3, :3] @ _rotations(ax.axis, value)
        else:
            x_fm[:, :3, 3] += value[:, None] * ax.axis
    return joint.parent_offset @ x_fm @ np.linalg.inv(joint.child_offset)


def chain_to(model: OsimModel, body: str) -> list[Joint]:
    """The joints from ground to ``body``, ground first."""
    chain = []
    while body in model.joints:
        joint = model.joints[body]
        chain.append(joint)
        body = joint.parent
    return chain[::-1]


def body_poses(model: OsimModel, q: Mapping[str, np.ndarray], bodies: Iterable[str]
               ) -> dict[str, np.ndarray]:
    """(n, 4, 4) poses in ground of ``bodies`` for coordinates ``q`` (name -> (n,) values,
    [rad] or [m]); each joint on the way is evaluated once."""
    n = len(next(iter(q.values())))
    cache: dict[str, np.ndarray] = {"ground": np.tile(np.eye(4), (n, 1, 1))}

    def pose(name: str) -> np.ndarray:
        if name not in cache:
            joint = model.joints[name]
            cache[name] = pose(joint.parent) @ joint_transform(joint, q, n)
        return cache[name]

    return {b: pose(b) for b in bodies}
