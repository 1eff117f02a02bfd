"""plan.png: joint angles, joint torques, and COG/ZMP against the shaded support region."""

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
    """Three panels sharing the time axis, in the style of the patent's Fig. 20-21."""
    fig, (ax_q, ax_tau, ax_x) = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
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
    lo, hi = plan.support_m
    ax_x.axhspan(lo, hi, color="tab:green", alpha=0.12, label="support region")
    ax_x.axhline(lo, color="tab:red", lw=0.8, ls="--")
    ax_x.axhline(hi, color="tab:red", lw=0.8, ls="--")
    ax_x.plot(t, plan.cog.zmp_ref_m[:, 0], color="k", ls=":", label="ZMP reference")
    ax_x.plot(t, plan.zmp_m[:, 0], color="tab:blue", label="ZMP (full model)")
    ax_x.plot(t, plan.com_m[:, 0], color="tab:orange", label="COG x")
    ax_x.set_ylabel("x from the ankle [m]")
    ax_x.set_xlabel("time [s]")
    ax_x.legend(loc="best", fontsize="small")
    ax_x.set_title(f"ZMP margin to the footplate edge: {plan.zmp_margin_m * 1000:.1f} mm",
                   fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
