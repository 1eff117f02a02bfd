"""frontal.png: a frontal closed-loop run in the style of the patent's Fig. 14-18.

Panels sharing the time axis: the joint angles with their references; the COG y, the ZMP y
of the whole reaction and of the stance foot alone, the capture point and the plan's ZMP,
against the stance foot's edges and the support region checked (shaded); the free foot's
x, y, z with its reference; the stance ankle disturbance and the inhibitor. Single stance is
shaded grey in every panel; lift-off (dashed) and touchdown (dotted) are marked, and the loss
of equilibrium by a red line.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if TYPE_CHECKING:
    from exotraj.simulation.frontal.simulator import FrontalResult

__all__ = ["plot_frontal"]


def _single_spans(t: np.ndarray, single: np.ndarray) -> list[tuple[float, float]]:
    edges = np.flatnonzero(np.diff(single.astype(int))) + 1
    bounds = np.r_[0, edges, len(t)]
    return [
        (float(t[a]), float(t[min(b, len(t) - 1)]))
        for a, b in zip(bounds[:-1], bounds[1:], strict=True)
        if single[a]
    ]


def _plot_joints(ax, result: FrontalResult, colors: list[str]) -> None:
    """The joint angles [deg] with their references (dotted)."""
    t = result.time_s
    for j, name in enumerate(result.joint_names):
        c = colors[j % len(colors)]
        ax.plot(t, np.degrees(result.angle_rad[:, j]), color=c, label=name)
        ax.plot(t, np.degrees(result.reference_rad[:, j]), color=c, ls=":", lw=0.9)
    ax.set_ylabel("joint angle [deg]")
    ax.legend(loc="best", fontsize="small", title="dotted: reference", title_fontsize="x-small")


def _plot_lateral_balance(ax, result: FrontalResult) -> None:
    """COG y, ZMP y (whole, stance foot), capture point and the plan's ZMP against the support
    region checked (shaded) and the stance foot's edges (dashed) [m]."""
    t = result.time_s
    support = result.support_y_m
    ax.fill_between(
        t,
        support[:, 0],
        support[:, 1],
        color="tab:green",
        alpha=0.08,
        label="support region checked",
    )
    ankle = result.stance_ankle_y_m
    half = float(np.min(support[:, 1] - support[:, 0])) / 2.0 if len(t) else 0.0
    for edge in (ankle - half, ankle + half):
        ax.axhline(edge, color="tab:red", lw=0.8, ls="--")
    ax.axhline(ankle, color="grey", lw=0.6)
    ax.plot(t, result.com_m[:, 1], color="tab:orange", label="COG y")
    ax.plot(t, result.zmp_m[:, 1], color="tab:blue", lw=0.9, label="ZMP y (whole)")
    ax.plot(t, result.stance_zmp_m[:, 1], color="tab:cyan", lw=0.8, label="ZMP y (stance foot)")
    ax.plot(t, result.capture_point_y_m, color="tab:purple", lw=0.9, label="capture point")
    if len(result.zmp_plan_m) == len(t):
        ax.plot(t, result.zmp_plan_m[:, 1], color="k", ls=":", label="plan's ZMP")
    if len(result.zmp_ref_y_m) == len(t):
        ax.plot(t, result.zmp_ref_y_m, color="0.5", ls="--", lw=0.8, label="ZMP reference")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize="small")


def _plot_foot(ax, result: FrontalResult, colors: list[str]) -> None:
    """The free foot's x, y, z [m] with its reference (dotted)."""
    t = result.time_s
    for i, axis in enumerate("xyz"):
        c = colors[i]
        ax.plot(t, result.foot_m[:, i], color=c, label=f"free foot {axis}")
        ax.plot(t, result.foot_ref_m[:, i], color=c, ls=":", lw=0.9)
    ax.set_ylabel("free foot [m]")
    ax.legend(
        loc="best", fontsize="small", title="dotted: reference", title_fontsize="x-small"
    )


def _plot_inputs(ax, result: FrontalResult) -> None:
    """The stance ankle disturbance [N m] and when the inhibitor is on (shaded)."""
    t = result.time_s
    ax.plot(t, result.disturbance_nm, color="tab:red", label="ankle disturbance [N m]")
    ax.fill_between(
        t,
        0,
        result.inhibited.astype(float) * max(1.0, np.ptp(result.disturbance_nm)),
        color="tab:olive",
        alpha=0.3,
        step="post",
        label="inhibitor on",
    )
    ax.set_ylabel("[N m]")
    ax.set_xlabel("time [s]")
    ax.legend(loc="best", fontsize="small")


def _mark_events(ax, result: FrontalResult) -> None:
    """Single stance shaded grey, lift-off (dashed), touchdown (dotted), the loss (red)."""
    for a, b in _single_spans(result.time_s, result.single_stance):
        ax.axvspan(a, b, color="grey", alpha=0.12, lw=0)
    for when, kind in zip(result.switch_times_s, result.switch_kinds, strict=True):
        ax.axvline(when, color="k", lw=0.7, ls="--" if kind == "double->single" else ":")
    if not result.equilibrium_kept and result.lost_at_s is not None:
        ax.axvline(result.lost_at_s, color="tab:red", lw=1.4)
    ax.grid(True, lw=0.3)


def plot_frontal(result: FrontalResult, path: str | Path, title: str = "") -> Path:
    """Write the figure of ``result`` to ``path`` (module docstring); returns the path."""
    fig, axes = plt.subplots(
        4, 1, figsize=(9, 12), sharex=True, gridspec_kw={"height_ratios": [3, 3, 3, 1.2]}
    )
    ax_q, ax_y, ax_foot, ax_dist = axes
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    _plot_joints(ax_q, result, colors)
    _plot_lateral_balance(ax_y, result)
    _plot_foot(ax_foot, result, colors)
    _plot_inputs(ax_dist, result)
    for ax in axes:
        _mark_events(ax, result)
    s = result.summary()
    lost = (
        f"equilibrium lost {result.lost_direction} at {result.lost_at_s:.3f} s"
        if not result.equilibrium_kept
        else "equilibrium kept"
    )
    fig.suptitle(
        (title or f"{result.exercise} / {result.scenario} ({result.binding})")
        + f"\nZMP {s['zmp_min_m']:+.3f}..{s['zmp_max_m']:+.3f} m, {lost}; grey: single stance",
        fontsize="medium",
    )
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
