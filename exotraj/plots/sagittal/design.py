"""The patent's Fig. 8-11 for a verified design, over the inertia spread (0.7, 1.0, 1.3 x M).

fig8_admittance.png (achieved vs desired C_o -> theta per joint), fig9_disturbance.png
(t -> theta against the desired patient compliance, dotted), fig10_sensitivity.png (S) and
fig11_complementary.png (T), magnitudes in dB of rad/(N m) (Fig. 8-9) or of a ratio (S, T).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from exotraj.design.extended_system import ExtendedSystem  # noqa: E402
from exotraj.design.sagittal.responses import (  # noqa: E402
    PLOT_INERTIA_SCALES,
    admittance_response,
    disturbance_response,
    loop_sensitivities,
    spread_systems,
)

__all__ = ["FIGURE_FILES", "plot_design"]

#: File names of Fig. 8-11, in order.
FIGURE_FILES = (
    "fig8_admittance.png",
    "fig9_disturbance.png",
    "fig10_sensitivity.png",
    "fig11_complementary.png",
)
#: Frequency range of the plots [rad/s] and points.
OMEGA_RANGE_RAD_S = (1e-2, 1e3)
OMEGA_POINTS = 300


def _db(x: np.ndarray) -> np.ndarray:
    return 20 * np.log10(np.maximum(np.abs(x), 1e-300))


def _figure(
    system: ExtendedSystem,
    omega,
    curves,
    title: str,
    ylabel: str,
    desired=None,
    desired_label: str = "desired",
    lam: float | None = None,
):
    names = system.plant.joint_names
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), sharey=True)
    for j, (ax, name) in enumerate(zip(np.atleast_1d(axes), names, strict=True)):
        for scale, g in curves:
            ax.semilogx(omega, _db(g[:, j, j]), label=f"M x {scale:g}")
        if desired is not None:
            ax.semilogx(omega, _db(desired[:, j]), "k:", label=desired_label)
        if lam is not None:
            ax.axvline(lam, color="0.6", lw=0.8, ls="--")
        ax.set_title(name)
        ax.set_xlabel("frequency [rad/s]")
        ax.grid(True, which="both", alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel(ylabel)
    np.atleast_1d(axes)[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_design(system: ExtendedSystem, controller, out_dir: str | Path) -> list[Path]:
    """Write Fig. 8-11 for ``controller`` = (A, B, C, D) on ``system``; return the paths."""
    out = Path(out_dir)
    low, high = OMEGA_RANGE_RAD_S
    omega = np.logspace(np.log10(low), np.log10(high), OMEGA_POINTS)
    req = system.requirements
    spread = list(zip(PLOT_INERTIA_SCALES, spread_systems(system), strict=True))
    desired = req.desired_admittance(1j * omega)
    lam = req.weight_bandwidth_rad_s
    adm = [(s, admittance_response(es, controller, omega)) for s, es in spread]
    dist = [(s, disturbance_response(es, controller, omega)) for s, es in spread]
    sens = [(s, loop_sensitivities(es, controller, omega)) for s, es in spread]
    figures = [
        _figure(
            system,
            omega,
            adm,
            "Fig. 8: closed-loop admittance C_o -> theta",
            "|theta / C_o| [dB rad/(N m)]",
            desired,
            "desired 1/(k_o + beta_o s)",
            lam,
        ),
        _figure(
            system,
            omega,
            dist,
            "Fig. 9: sensitivity to torque disturbances t -> theta",
            "|theta / t| [dB rad/(N m)]",
            desired,
            "patient compliance",
            lam,
        ),
        _figure(
            system,
            omega,
            [(s, st[0]) for s, st in sens],
            "Fig. 10: loop sensitivity S at theta",
            "|S| [dB]",
            lam=lam,
        ),
        _figure(
            system,
            omega,
            [(s, st[1]) for s, st in sens],
            "Fig. 11: complementary sensitivity T at theta",
            "|T| [dB]",
            lam=lam,
        ),
    ]
    paths = []
    for fig, name in zip(figures, FIGURE_FILES, strict=True):
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
