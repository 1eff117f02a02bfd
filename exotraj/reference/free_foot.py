"""The frontal free foot on the joint NLP's nodes: bound to its footplate in double stance, at
its lift height in single stance, unloaded at lift-off on a passive stance ankle."""

from __future__ import annotations

import numpy as np

from exotraj.protocol import Protocol
from exotraj.reference.foot_contact import FootBinding
from exotraj.reference.layout import PlanLayout, per_sample
from exotraj.reference.rests import foot_lift_path

__all__ = ["free_foot_binding"]


def free_foot_binding(protocol: Protocol, layout: PlanLayout, joints: tuple[str, ...],
                      t_nodes: np.ndarray, passive_stance_ankle: bool, ankle_height_m: float
                      ) -> tuple[FootBinding | None, np.ndarray | None, np.ndarray | None]:
    """(foot binding, fixed joints, passive joints) on the NLP's nodes ``t_nodes`` [s]; all
    None without a free foot (sagittal). The free foot is bound to its footplate in double
    stance and to its lift height in single stance; its x is held through the free leg's
    sagittal joints (fixed in double stance), y and z are bound; its ankle is
    ``ankle_height_m`` [m] above its sole point."""
    if layout.free_foot is None:
        return None, None, None
    key_t = protocol.keyframe_times_s
    n_nodes = len(t_nodes)
    lift = foot_lift_path(protocol, t_nodes)
    double_nodes = per_sample(layout.double, np.asarray(key_t), t_nodes)
    target = np.column_stack([np.zeros(n_nodes), np.full(n_nodes, layout.free_ankle_y_m),
                              np.where(double_nodes, 0.0, lift)])
    bound = np.column_stack([np.zeros(n_nodes, bool), np.ones(n_nodes, bool),
                             np.ones(n_nodes, bool)])
    sagittal = np.array(["pitch" in j for j in joints])
    fixed = double_nodes[:, None] & sagittal[None, :]
    contact = double_nodes.copy()
    passive = None
    if passive_stance_ankle:  # joints[0]: the stance ankle roll
        # The lift-off node too: the foot is unloaded there (no contact force), so the
        # ankle torque is continuous into single stance.
        liftoff = np.r_[double_nodes[:-1] & ~double_nodes[1:], False]
        contact &= ~liftoff
        passive = ~contact[:, None] & (np.arange(len(joints)) == 0)[None, :]
    return (FootBinding(layout.free_foot, target, bound, contact,
                        np.array([0.0, 0.0, ankle_height_m])), fixed, passive)
