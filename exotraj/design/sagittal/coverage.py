"""Which postures of an exercise each design holds, and whether the scheduled blend holds it.

The frozen linearization: at each sample t of the exercise's reference, the plant is
linearized at the reference posture theta_ref(t) (``exotraj.model.linearize``: mass matrix,
damping, gravity stiffness, motor lag) and the loop is closed with a controller's feedback
part (its theta - theta_ref and theta' inputs; the EMG input y_o enters open loop and cannot
change stability). The spectral abscissa of that loop (the largest real part of its poles,
[rad/s]) < 0 is the posture's "this design holds it". ``measure_coverage`` gives it for each
design of a ``PostureSchedule`` alone and for the blend that runs: every design in parallel on
the same inputs (``exotraj.control.sagittal.scheduled``), outputs weighted by
``PostureSchedule.weights``
of the scheduling angle theta_ref(t)[j].

Why the blend may be scheduled, and how slowly (the slow-variation argument). Along the
exercise the blended loop is a linear time-varying system x' = A(t) x (the frozen
linearizations, piecewise constant over ``step_s``), and every frozen A(t) is Hurwitz (the
frozen-time test above, with its margin). Frozen stability alone does not make the LTV system
stable when A(t) varies fast (switching between stable systems can diverge); it does when the
variation is slow enough. The exercise starts and ends at the same posture (sit-stand cycle,
quiet standing) or is repeated back to back, so the LTV system is periodic with period T, and
Floquet theory decides exactly (for that model): it is exponentially stable iff the monodromy
matrix Phi(T, 0) = prod_k exp(A_k dt_k) has spectral radius rho < 1; its Floquet exponent
log(rho) / T [1/s] is the achieved decay rate. ``measure_coverage`` computes it at the exercise's
own speed and with time compressed by each of ``SPEEDUPS`` (the same postures passed through
that many times faster, so the blend weights and the plant change that much faster): the
largest speed-up that keeps a negative exponent is how much slower than "too fast" the
schedule runs, and a schedule driven too fast shows a positive exponent instead of being hidden
by the frozen-time test. (A direct Lyapunov certificate, |P'(t)| < 1 with A^T P + P A = -I,
was tried and is useless here: the loop's poles span 2.5..440 rad/s and P's conditioning makes
the bound fail by orders of magnitude even at rest.) What this model leaves out: the
velocity-dependent terms of the nonlinear dynamics (Coriolis), which the closed-loop
simulation has.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from exotraj.arrays import read_only
from exotraj.design.sagittal.family import PostureSchedule
from exotraj.errors import DesignError
from exotraj.model import Robot, linearize
from exotraj.model.linear_plant import JointSpacePlant

__all__ = [
    "COVERAGE_STEP_S",
    "SPEEDUPS",
    "PostureCoverage",
    "blend_controllers",
    "loop_abscissa",
    "floquet_exponent",
    "loop_matrix",
    "measure_coverage",
]

#: Sampling of the exercise for the frozen linearizations [s] (a posture every 20 ms: the
#: reference moves at most ~1.5 rad/s, 0.03 rad between samples).
COVERAGE_STEP_S = 0.02
#: Time compressions of the exercise at which the Floquet exponent is computed [-].
SPEEDUPS = (1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0)


def blend_controllers(
    controllers: Sequence[tuple[np.ndarray, ...]], weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The parallel controller that runs: states stacked, every design on the same inputs,
    output sum_i w_i (C_i x_i + D_i y). (A, B, C, D)."""
    a = scipy.linalg.block_diag(*[c[0] for c in controllers])
    b = np.vstack([c[1] for c in controllers])
    c = np.hstack([w * k[2] for w, k in zip(weights, controllers, strict=True)])
    d = sum(w * k[3] for w, k in zip(weights, controllers, strict=True))
    return a, b, c, np.asarray(d)


def loop_matrix(plant: JointSpacePlant, controller: tuple[np.ndarray, ...]) -> np.ndarray:
    """The state matrix of the plant (``JointSpacePlant.state_space``: [theta, theta',
    tau_motor]) in the loop of the controller's feedback part: u = K [0; theta - theta_ref;
    theta'] (the reference a constant, the EMG open loop)."""
    a_k, b_k, c_k, d_k = controller
    n = plant.n_joints
    ss = plant.state_space()
    b_u, c_y = ss.B[:, :n], ss.C  # motor command in; [theta, theta'] out
    b_fb, d_fb = b_k[:, n : 3 * n], d_k[:, n : 3 * n]
    return np.block([[ss.A + b_u @ d_fb @ c_y, b_u @ c_k], [b_fb @ c_y, a_k]])


def loop_abscissa(plant: JointSpacePlant, controller: tuple[np.ndarray, ...]) -> float:
    """Largest real part of the loop's poles [rad/s] (< 0: stable)."""
    return float(np.max(np.linalg.eigvals(loop_matrix(plant, controller)).real))


@dataclass(frozen=True, slots=True)
class PostureCoverage:
    """The frozen linearizations of one exercise (module docstring).

    time_s (m,) [s], posture_rad (m, n) [rad]: the samples; scheduling_rad (m,): the
    scheduling angle; abscissa_rad_s (n_designs, m): each design alone; blended_abscissa_rad_s
    (m,): the blend that runs; speedups (k,) [-] and floquet_exponent_per_s (k,) [1/s]: the
    blended LTV loop's Floquet exponent with the exercise run that many times faster.
    """

    time_s: np.ndarray
    posture_rad: np.ndarray
    scheduling_rad: np.ndarray
    abscissa_rad_s: np.ndarray
    blended_abscissa_rad_s: np.ndarray
    speedups: np.ndarray
    floquet_exponent_per_s: np.ndarray

    def __post_init__(self) -> None:
        for name in (
            "time_s",
            "posture_rad",
            "scheduling_rad",
            "abscissa_rad_s",
            "blended_abscissa_rad_s",
            "speedups",
            "floquet_exponent_per_s",
        ):
            object.__setattr__(self, name, read_only(getattr(self, name)))

    @property
    def stable_mask(self) -> np.ndarray:
        """(n_designs, m): the design alone holds the sample."""
        return self.abscissa_rad_s < 0

    @property
    def union_covers(self) -> bool:
        """Every sample is held by at least one design alone."""
        return bool(np.all(self.stable_mask.any(axis=0)))

    @property
    def blend_stable(self) -> bool:
        """The blend that runs is stable at every frozen sample."""
        return bool(np.all(self.blended_abscissa_rad_s < 0))

    @property
    def blend_margin_rad_s(self) -> float:
        """-max spectral abscissa of the blend over the exercise [rad/s] (> 0: stable)."""
        return float(-np.max(self.blended_abscissa_rad_s))

    @property
    def exercise_floquet_exponent_per_s(self) -> float:
        """The Floquet exponent at the exercise's own speed [1/s] (< 0: the LTV loop decays)."""
        return float(self.floquet_exponent_per_s[0])

    @property
    def slow_enough(self) -> bool:
        """Frozen-stable at every sample and the LTV loop stable at the exercise's speed."""
        return self.blend_stable and self.exercise_floquet_exponent_per_s < 0

    @property
    def max_stable_speedup(self) -> float:
        """The largest speed-up of ``speedups`` up to which every exponent is negative
        (0 if even the exercise's own speed is not)."""
        ok = self.floquet_exponent_per_s < 0
        bad = np.flatnonzero(~ok)
        last = len(ok) if bad.size == 0 else int(bad[0])
        return float(self.speedups[last - 1]) if last else 0.0

    def stable_ranges_rad(self, design: int) -> list[tuple[float, float]]:
        """Scheduling-angle intervals [rad] of the contiguous runs of samples where
        ``design`` alone is stable (in time order)."""
        mask, angle = self.stable_mask[design], self.scheduling_rad
        runs, start = [], None
        for i, ok in enumerate(np.append(mask, False)):
            if ok and start is None:
                start = i
            elif not ok and start is not None:
                seg = angle[start:i]
                runs.append((float(seg.min()), float(seg.max())))
                start = None
        return runs


def floquet_exponent(matrices: list[np.ndarray], durations_s: np.ndarray) -> float:
    """log(rho(Phi)) / T [1/s] of x' = A_k x held for ``durations_s[k]`` [s] each, repeated
    (Phi = prod_k exp(A_k dt_k), T = sum dt_k)."""
    phi = np.eye(matrices[0].shape[0])
    for a, dt in zip(matrices, durations_s, strict=True):
        phi = scipy.linalg.expm(a * dt) @ phi
    rho = float(np.max(np.abs(np.linalg.eigvals(phi))))
    return float(np.log(rho) / np.sum(durations_s)) if rho > 0 else -np.inf


def measure_coverage(
    schedule: PostureSchedule,
    robot: Robot,
    time_s: np.ndarray,
    posture_rad: np.ndarray,
    step_s: float = COVERAGE_STEP_S,
    speedups: tuple[float, ...] = SPEEDUPS,
    motor_time_constant_s: float = 0.01,
) -> PostureCoverage:
    """The frozen linearizations of ``schedule`` along the reference (``time_s`` (m,) [s],
    ``posture_rad`` (m, n) [rad]) every ``step_s`` [s], and the Floquet exponents of the
    blended loop at ``speedups`` (module docstring; the first should be 1, the exercise)."""
    t = np.asarray(time_s, dtype=float)
    q = np.asarray(posture_rad, dtype=float)
    if q.ndim != 2 or q.shape != (len(t), robot.nq) or len(t) < 2:
        raise DesignError(
            f"posture_rad: shape {q.shape}: expected ({len(t)}, {robot.nq}) "
            "(one posture per time sample, 2 or more samples)"
        )
    if not (np.isfinite(step_s) and step_s > 0):
        raise DesignError(f"step_s = {step_s!r}: expected > 0 [s]")
    if not speedups or any(not (np.isfinite(c) and c > 0) for c in speedups):
        raise DesignError(f"speedups = {speedups!r}: expected one or more factors > 0")
    dt = float(np.median(np.diff(t)))
    idx = np.unique(np.append(np.arange(0, len(t), max(1, int(round(step_s / dt)))), len(t) - 1))
    controllers = [p.controller for p in schedule.points]
    j = schedule.joint_index
    alone = np.zeros((len(controllers), len(idx)))
    blended = np.zeros(len(idx))
    loops: list[np.ndarray] = []
    for col, i in enumerate(idx):
        plant = linearize(robot, q[i], motor_time_constant_s)
        for d, k in enumerate(controllers):
            alone[d, col] = loop_abscissa(plant, k)
        loops.append(loop_matrix(plant, blend_controllers(controllers, schedule.weights(q[i, j]))))
        blended[col] = np.max(np.linalg.eigvals(loops[-1]).real)
    # sample k's loop holds from its time to the next sample's
    held = np.diff(t[idx])
    exponents = [floquet_exponent(loops[:-1], held / c) for c in speedups]
    return PostureCoverage(
        t[idx], q[idx], q[idx, j], alone, blended, np.array(speedups, float), np.array(exponents)
    )
