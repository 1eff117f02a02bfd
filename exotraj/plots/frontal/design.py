"""Fig. 8-11 of a verified frontal design (Fig. 12 system), over the inertia spread.

fig8_foot_admittance.png (achieved vs desired C_o -> free-foot y, z, per hip torque),
fig9_foot_disturbance.png (t on the ankle and the hips -> foot y, z), fig10_sensitivity.png
(S at the hips' velocity commands) and fig11_complementary.png (T there); magnitudes in dB of
m/(N m) (Fig. 8-9) or of a ratio (S, T).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from exotraj.design.extended_system import ExtendedSystem  # noqa: E402
from exotraj.design.frontal.responses import (  # noqa: E402
    PLOT_INERTIA_SCALES,
    desired_foot_admittance,
    foot_admittance_response,
    foot_disturbance_response,
    frontal_parts,
    input_sensitivities,
    spread_frontal_systems,
)

__all__ = ["FRONTAL_FIGURE_FILES", "plot_frontal_design"]

#: File names of the frontal Fig. 8-11, in order.
FRONTAL_FIGURE_FILES = (
    "fig8_foot_admittance.png",
    "fig9_foot_disturbance.png",
    "fig10_sensitivity.png",
    "fig11_complementary.png",
)
#: Frequency range of the plots [rad/s] and points.
OMEGA_RANGE_RAD_S = (1e-2, 1e3)
OMEGA_POINTS = 300
FOOT_AXES = ("foot y", "foot z")


def _db(x: np.ndarray) -> np.ndarray:
    return 20 * np.log10(np.maximum(np.abs(x), 1e-300))


def _grid(omega, curves, rows, cols, title, ylabel, desired=None, lam=None):
    fig, axes = plt.subplots(
        len(rows), len(cols), figsize=(3.8 * len(cols), 3.0 * len(rows)), sharex=True, squeeze=False
    )
    for i, row in enumerate(rows):
        for j, col in enumerate(cols):
            ax = axes[i, j]
            for scale, g in curves:
                ax.semilogx(omega, _db(g[:, i, j]), label=f"M x {scale:g}")
            if desired is not None:
                ax.semilogx(omega, _db(desired[:, i, j]), "k:", label="desired")
            if lam is not None:
                ax.axvline(lam, color="0.6", lw=0.8, ls="--")
            ax.set_title(f"{col} -> {row}", fontsize=9)
            ax.grid(True, which="both", alpha=0.3)
        axes[i, 0].set_ylabel(ylabel)
    for ax in axes[-1]:
        ax.set_xlabel("frequency [rad/s]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_frontal_design(system: ExtendedSystem, controller, out_dir: str | Path) -> list[Path]:
    """Write the frontal Fig. 8-11 for ``controller`` = (A, B, C, D); return the paths."""
    out = Path(out_dir)
    omega = np.logspace(
        np.log10(OMEGA_RANGE_RAD_S[0]), np.log10(OMEGA_RANGE_RAD_S[1]), OMEGA_POINTS
    )
    plant, req = frontal_parts(system)
    names = plant.joint_names
    hips = [names[i] for i in plant.actuated]
    lam = req.weight_bandwidth_rad_s
    spread = list(zip(PLOT_INERTIA_SCALES, spread_frontal_systems(system), strict=True))
    adm = [(s, foot_admittance_response(es, controller, omega)) for s, es in spread]
    dist = [(s, foot_disturbance_response(es, controller, omega)) for s, es in spread]
    sens = [(s, input_sensitivities(es, controller, omega)) for s, es in spread]
    commands = [f"{h} command" for h in hips]
    figures = [
        _grid(
            omega,
            adm,
            FOOT_AXES,
            [f"C_o {h}" for h in hips],
            "Fig. 8 (frontal): closed-loop foot admittance C_o -> yz",
            "[dB m/(N m)]",
            desired_foot_admittance(system, omega),
            lam,
        ),
        _grid(
            omega,
            dist,
            FOOT_AXES,
            [f"t {n}" for n in names],
            "Fig. 9 (frontal): torque disturbances t -> yz",
            "[dB m/(N m)]",
            lam=lam,
        ),
        _grid(
            omega,
            [(s, st[0]) for s, st in sens],
            commands,
            commands,
            "Fig. 10 (frontal): sensitivity S at the hips' velocity commands",
            "|S| [dB]",
            lam=lam,
        ),
        _grid(
            omega,
            [(s, st[1]) for s, st in sens],
            commands,
            commands,
            "Fig. 11 (frontal): complementary sensitivity T at the hips' commands",
            "|T| [dB]",
            lam=lam,
        ),
    ]
    paths = []
    for fig, name in zip(figures, FRONTAL_FIGURE_FILES, strict=True):
        path = out / name
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    return paths
