"""plan.png: joint angles, joint torques, and COG/ZMP against the shaded support region
(frontal: also the free foot's lift)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if TYPE_CHECKING:
    from exotraj.reference.plan import Plan

__all__ = ["plot_plan"]


def plot_plan(plan: Plan, path: str | Path) -> None:
    """Panels sharing the time axis, in the style of the patent's Fig. 20-21 (sagittal) and
    Fig. 14-18 (frontal)."""
    frontal = plan.axis == 1
    n_panels = 4 if frontal else 3
    fig, axes = plt.subplots(n_panels, 1, figsize=(9, 3 * n_panels), sharex=True)
    ax_q, ax_tau, ax_x = axes[0], axes[1], axes[2]
    t = plan.time_s
    for j, name in enumerate(plan.joint_names):
        ax_q.plot(t, np.degrees(plan.angle_rad[:, j]), label=name)
        ax_tau.plot(t, plan.torque_nm[:, j], label=name)
    ax_q.set_ylabel("joint angle [deg]")
    ax_q.legend(loc="best", fontsize="small")
    ax_q.set_title(f"{plan.protocol.name}: {plan.patient.height_m:g} m, "
                   f"{plan.patient.mass_kg:g} kg ({plan.patient.table})")
    ax_tau.set_ylabel("motor torque [N m]")
    ax_tau.legend(loc="best", fontsize="small")
    axis = plan.axis
    name = "xy"[axis]
    ax_x.fill_between(t, plan.support_lower_m[:, axis], plan.support_upper_m[:, axis],
                      color="tab:green", alpha=0.12, step="mid", label="support region")
    ax_x.plot(t, plan.support_lower_m[:, axis], color="tab:red", lw=0.8, ls="--")
    ax_x.plot(t, plan.support_upper_m[:, axis], color="tab:red", lw=0.8, ls="--")
    ax_x.plot(t, plan.cog.zmp_ref_m[:, 0], color="k", ls=":", label="ZMP reference")
    ax_x.plot(t, plan.zmp_m[:, axis], color="tab:blue", label="ZMP (full model)")
    ax_x.plot(t, plan.com_m[:, axis], color="tab:orange", label=f"COG {name}")
    ax_x.set_ylabel(f"{name} [m]" + ("" if frontal else " from the ankle"))
    ax_x.legend(loc="best", fontsize="small")
    ax_x.set_title(f"ZMP margin to the support edge: {plan.zmp_margin_m * 1000:.1f} mm",
                   fontsize="small")
    if frontal:
        ax_f = axes[3]
        for i, label in enumerate(("x", "y", "z")):
            ax_f.plot(t, plan.foot_m[:, i], label=f"free foot {label}")
        ax_f.set_ylabel("free foot [m]")
        ax_f.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
