"""simulation.png: a closed-loop run in the style of the patent's Fig. 20-29.

Panels sharing the time axis: the joint angles (the generalized coordinates, with the
references the primary loop was given); the COG x, the ZMP x from the dynamics, the ZMP
reference, the estimated ZMP and both thresholds of the support region (shaded), with the
loss of equilibrium marked; the motor and patient torques; the inhibitor's state.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if TYPE_CHECKING:
    from exotraj.simulation.sagittal.result import SimulationResult

__all__ = ["plot_simulation"]


def plot_simulation(result: SimulationResult, path: str | Path, title: str = "") -> None:
    """Write the figure of ``result`` to ``path`` (module docstring)."""
    fig, axes = plt.subplots(
        4, 1, figsize=(9, 11), sharex=True, gridspec_kw={"height_ratios": [3, 3, 3, 1]}
    )
    ax_q, ax_x, ax_tau, ax_inh = axes
    t = result.time_s
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    commanded = result.reference_angle_rad + result.delta_rad
    for j, name in enumerate(result.joint_names):
        c = colors[j % len(colors)]
        ax_q.plot(t, np.degrees(result.angle_rad[:, j]), color=c, label=name)
        ax_q.plot(t, np.degrees(result.reference_angle_rad[:, j]), color=c, ls=":", lw=0.9)
        if result.posture_control:
            ax_q.plot(t, np.degrees(commanded[:, j]), color=c, ls="--", lw=0.8)
        ax_tau.plot(t, result.motor_torque_nm[:, j], color=c, label=f"{name} motor")
        ax_tau.plot(
            t, result.patient_torque_nm[:, j], color=c, ls="--", lw=0.9, label=f"{name} patient"
        )
    ax_q.set_ylabel("joint angle [deg]")
    ax_q.legend(
        loc="best",
        fontsize="small",
        title="solid: measured, dotted: reference, dashed: + postural correction",
        title_fontsize="x-small",
    )
    lo, hi = result.support_m
    ax_x.axhspan(lo, hi, color="tab:green", alpha=0.10, label="support region")
    for edge in (lo, hi):
        ax_x.axhline(edge, color="tab:red", lw=0.9, ls="--")
    ax_x.plot(t, result.com_m[:, 0], color="tab:orange", label="COG x")
    ax_x.plot(t, result.zmp_x_m[:, 0], color="tab:blue", label="ZMP x (dynamics)")
    ax_x.plot(t, result.zmp_est_x_m[:, 0], color="tab:cyan", lw=0.8, label="ZMP x (estimate)")
    ax_x.plot(t, result.zmp_plan_x_m[:, 0], color="k", ls=":", label="plan's ZMP")
    ax_x.plot(t, result.zmp_ref_x_m[:, 0], color="0.5", ls="--", lw=0.8, label="ZMP reference")
    ax_x.set_ylabel("x from the ankle [m]")
    headline = (
        f"ZMP {result.zmp_min_m:+.3f}..{result.zmp_max_m:+.3f} m, thresholds "
        f"{lo:+.2f} / {hi:+.2f} m, margin {result.zmp_margin_m * 1000:.1f} mm"
    )
    if not result.equilibrium_kept:
        for ax in axes:
            ax.axvline(result.lost_at_s, color="tab:red", lw=1.2)
        ax_x.annotate(
            f"equilibrium lost {result.lost_direction}\nat {result.lost_at_s:.2f} s",
            xy=(result.lost_at_s, float(result.zmp_x_m[-1, 0])),
            fontsize="small",
            color="tab:red",
            ha="right",
            va="center",
        )
        headline += f"; lost {result.lost_direction} at {result.lost_at_s:.3f} s"
    ax_x.set_title(headline, fontsize="small")
    ax_x.legend(loc="best", fontsize="small")
    ax_tau.set_ylabel("torque [N m]")
    ax_tau.legend(loc="best", fontsize="x-small", ncol=2)
    ax_inh.fill_between(
        t, result.inhibitor_on.astype(float), step="post", color="tab:purple", alpha=0.5
    )
    ax_inh.set_ylim(-0.1, 1.1)
    ax_inh.set_yticks([0, 1], ["off", "on"])
    ax_inh.set_ylabel("inhibitor")
    ax_inh.set_xlabel("time [s]")
    loops = ("postural loop on" if result.posture_control else "postural loop off") + (
        ", inhibitor on" if result.inhibitor else ", inhibitor off"
    )
    ax_q.set_title(
        title or f"{result.exercise} / {result.scenario} ({result.references} references; {loops})"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
