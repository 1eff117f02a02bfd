"""The fixed-structure robust 2-DOF design as a CasADi NLP solved by Ipopt.

Structure (``exotraj.design.structured``): copies of the motor, muscle, theta_o and weight
dynamics plus a static gain u = K [y; x_c], y = [y_o, theta - theta_ref, theta'] (feedforward
from the EMG through the copies and directly, feedback from the joints): order 12 (sagittal
admittance) or 9 (impedance). Warm start: the H-infinity state feedback at a few multiples of
gamma_opt read on this structure, the best by its sweep norm. The NLP (``exotraj.design.
gain_nlp``): min l = log gamma^2 over the entries of K, scaled by their warm-start size,
subject to a smooth bound of sigma_max^2 <= e^l on a continuous and a 1 kHz frequency grid.

Stability and the controller-pole limit are not smooth constraints here: each solve is boxed
in a trust region around its start, and every candidate is screened on dense sweeps (closed-loop
poles, 1 kHz loop, controller poles, discrete vs continuous norm); one that fails or does not
improve is rejected for the previous one and the trust region halves. The chosen candidate is
then verified in full (``verify_design``: norm routine, inertia spread) and must pass
``check_design``. The grids are refined in rounds: after each solve dense sweeps of the
continuous and the discrete loop (of the candidate where it is stable) find the peaks of
sigma_max, they join the grids, and the NLP is re-solved.

On the default patient (admittance form, with the torque-rate budget of
``exotraj.design.scalings``) this reaches 1.041 x gamma_opt (1.0747 vs 1.0323) with 12 states,
poles <= 240 rad/s, 1 kHz within 1.1 % (balanced truncation of the full-order controller:
1.23 x at 12 states); ankle feedthrough -1.07e4 N m/rad, -1.57e3 N m s/rad.

Closed-loop cost of the gains (``exotraj check --controller DIR``, ZMP margin [mm], measured):
without the rate budget (z_u = u / 300 N m) the NLP reached ankle gains of -3.7e4 N m/rad and
-5.1e3 N m s/rad and lost margin against the balanced truncation: quiet_standing 39.3 vs 44.9,
limits_of_equilibrium 36.1 vs 43.7 (standing designs); sit_stand_cycle 3.5 vs 15.2 (squat
design), -0.1 (lost) vs 7.2 (posture schedule). With it: 46.4, 42.9; 17.8; 17.4 (the default
law 47.1, 45.0, 17.4). The loss was not the sensor noise (the same margins with the noise off)
but the stiffness of the loop away from its linearization.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from exotraj.design.controller_form import reduce_controller
from exotraj.design.extended_system import ExtendedSystem
from exotraj.design.gain_nlp import (
    GainProblem,
    discrete_grid,
    discrete_loop,
    sweep_peaks,
)
from exotraj.design.hinf_reference import (
    FullOrderResult,
    state_feedback_gain,
    synthesize_full_order,
)
from exotraj.design.structured import (
    CopyStructure,
    copy_structure,
    gain_from_state_feedback,
)
from exotraj.design.verify import (
    DISCRETE_RTOL,
    SAMPLE_TIME_S,
    DesignResult,
    check_design,
    close_loop,
    sweep_norm,
    verify_design,
)
from exotraj.errors import DesignError

__all__ = ["SynthesisOptions", "synthesize_controller", "synthesize_reduced"]

#: The warm start is the state feedback at the first of these multiples of gamma_opt whose copy
#: controller stabilizes the loop. Closer to gamma_opt the gains grow (ankle velocity
#: feedthrough 5.4e3 N m s/rad at 1.01 x, 2.3e3 at 1.1 x, seated-squat plant) and so does the
#: ankle torque they put on the sensor noise: designed at the seated squat and run over the
#: sit-to-stand cycle (tests/control/test_designed.py), the ZMP margin was -4 mm (equilibrium
#: lost) from 1.01 x, +9 mm from 1.05 x, +17 mm from 1.1 x (measured). 1.05 x starts the NLP
#: within the issue's 5 %. (Measured before the torque-rate budget of the extended system,
#: which lowered the gains 3-4 x: see the module docstring.) A backoff whose copy controller has
#: a pole beyond the limit is skipped (the NLP's screen rejects every step from it).
WARM_START_BACKOFFS = (1.05, 1.1, 1.2, 1.5, 2.0)
#: Fractions of the NLP's step tried in turn until one passes the screen and improves.
BACKTRACK_STEPS = (1.0, 0.5, 0.25)
#: The reduced design residualizes modes faster than this fraction of the pole limit.
WARM_START_POLE_FRACTION = 0.9
#: A gain column that is zero at the warm start (the direct EMG feedforward) varies on this
#: scale: u and y_o are both torques [N m / N m].
ZERO_COLUMN_SCALE = 1.0
#: Other entries vary on at least this fraction of their column's largest entry.
ENTRY_SCALE_FLOOR = 1e-3


@dataclass(frozen=True, slots=True)
class SynthesisOptions:
    """Largest controller order, pole limit [rad/s], grid and solver settings.

    grid_points: initial log grid from grid_min_rad_s to 10 x the fastest closed-loop pole of
    the warm start; refine_rounds: rounds after the first solve, each adding the sweeps'
    peaks; max_iter: Ipopt iterations per round; trust_region: each gain entry moves by at
    most this x its scale per round (halved after a rejected round); discrete: also bound the
    1 kHz loop; ipopt_options: passed to Ipopt unchanged.
    """

    order: int = 12
    pole_limit_rad_s: float = 2 * np.pi * 100
    grid_points: int = 20
    grid_min_rad_s: float = 1e-2
    refine_rounds: int = 2
    max_iter: int = 30
    trust_region: float = 0.15
    discrete: bool = True
    ipopt_options: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        if self.order < 1:
            raise DesignError(f"order = {self.order}: expected a controller order >= 1")
        if not self.pole_limit_rad_s > 0 or not self.grid_min_rad_s > 0:
            raise DesignError(
                f"pole_limit_rad_s = {self.pole_limit_rad_s}, grid_min_rad_s = "
                f"{self.grid_min_rad_s}: expected both > 0"
            )
        if self.grid_points < 2 or self.refine_rounds < 0 or self.max_iter < 1:
            raise DesignError(
                f"grid_points = {self.grid_points}, refine_rounds = "
                f"{self.refine_rounds}, max_iter = {self.max_iter}: expected "
                ">= 2, >= 0, >= 1"
            )
        if not 0 < self.trust_region:
            raise DesignError(f"trust_region = {self.trust_region}: expected > 0")


def _entry_scale(gain: np.ndarray) -> np.ndarray:
    """The scale of each gain entry: its warm-start size, floored within its column."""
    col = np.abs(gain).max(axis=0)
    floor = np.where(col > 0, ENTRY_SCALE_FLOOR * col, ZERO_COLUMN_SCALE)
    return np.maximum(np.abs(gain), floor[None, :])


def _warm_start(
    system: ExtendedSystem,
    structure: CopyStructure,
    full: FullOrderResult,
    pole_limit_rad_s: float = np.inf,
) -> tuple[np.ndarray, float, float]:
    """(gain, sweep norm, backoff) of the state feedback at the first of WARM_START_BACKOFFS x
    gamma_opt that stabilizes the loop when read on the copy structure with every controller
    pole within ``pole_limit_rad_s`` [rad/s] (the NLP's screen cannot move a pole back
    inside); the first that stabilizes if none has its poles inside."""
    first = None
    for backoff in WARM_START_BACKOFFS:
        feedback = state_feedback_gain(system, backoff * full.gamma_opt)
        if feedback is None:
            continue
        gain = gain_from_state_feedback(system, structure, feedback)
        controller = structure.controller(gain)
        loop = close_loop(system, *controller)
        if np.linalg.eigvals(loop[0]).real.max() < 0:
            found = (gain, sweep_norm(*loop)[0], backoff)
            if np.abs(np.linalg.eigvals(controller[0])).max() <= pole_limit_rad_s:
                return found
            first = first or found
    if first is not None:
        return first
    raise DesignError(
        "no H-infinity state feedback read on the copy structure stabilizes "
        f"the loop (backoffs {WARM_START_BACKOFFS} x gamma_opt)"
    )


def synthesize_controller(
    system: ExtendedSystem,
    options: SynthesisOptions | None = None,
    full: FullOrderResult | None = None,
) -> DesignResult:
    """Design the copy-structure controller on ``system`` by the gain NLP, warm-started from
    the H-infinity state feedback; screen every round (``_screen``), verify the best candidate
    and return it if it passes ``check_design`` (else the next best, else the warm start).
    ``full``: the full-order result, if already known."""

    opt = options or SynthesisOptions()
    t0 = time.perf_counter()
    full = full or synthesize_full_order(system, cross_check_slycot=False)
    structure = copy_structure(system)
    if structure.order > opt.order:
        raise DesignError(
            f"the copy structure of {structure.groups} has {structure.order} "
            f"states, more than the order {opt.order} asked"
        )
    gain, norm_ws, backoff = _warm_start(system, structure, full, opt.pole_limit_rad_s)
    scale = _entry_scale(gain)
    problem = GainProblem(system, structure)

    notes = [
        f"copies of {', '.join(structure.groups)} ({structure.order} states), warm start: "
        f"state feedback at {backoff:g} x gamma_opt, sweep norm {norm_ws:.4g}"
    ]
    norm, fails, peaks, peaks_d = _screen(system, structure, gain, opt.pole_limit_rad_s)
    accepted = [(norm, gain, norm)] if not fails else []  # (sweep norm, gain, NLP gamma)
    grid, grid_d = _initial_grids(system, structure, gain, opt, peaks, peaks_d)
    trust, iterations, nlp_time = opt.trust_region, 0, 0.0
    for rnd in range(opt.refine_rounds + 1):
        t_round = time.perf_counter()
        cand, gamma_of, its, status = problem.solve(
            gain, scale, grid, grid_d, trust, opt.max_iter, opt.ipopt_options
        )
        nlp_time += time.perf_counter() - t_round
        iterations += its
        # Backtrack along the step when the full step fails the screen (a grid NLP cannot see
        # instability); every stable trial's peaks join the grids.
        outcome = []
        for step in BACKTRACK_STEPS:
            trial = gain + step * (cand - gain)
            norm, fails, peaks, peaks_d = _screen(system, structure, trial, opt.pole_limit_rad_s)
            grid = np.unique(np.r_[grid, peaks])
            if opt.discrete:
                grid_d = np.unique(np.r_[grid_d, discrete_grid(peaks_d)])
            better = not fails and (not accepted or norm < accepted[-1][0])
            outcome.append(
                f"step {step:g}: sweep {norm:.4g}"
                + ("" if better else f" rejected ({'; '.join(fails) or 'not better'})")
            )
            if better:
                accepted.append((norm, trial, gamma_of(trial)))
                break
        notes.append(
            f"round {rnd}: {grid.size} + {grid_d.size} frequencies, trust {trust:g}, "
            f"NLP gamma {gamma_of(cand):.4g}, {its} iterations, {status}, "
            f"{time.perf_counter() - t_round:.2f} s; " + ", ".join(outcome)
        )
        if accepted and accepted[-1][1] is trial:
            gain = trial
        if step < 1 or not better:
            trust *= 0.5
    notes.append(f"Ipopt: {iterations} iterations, {nlp_time:.2f} s")
    result = _verify_best(system, structure, accepted or [(norm_ws, gain, norm_ws)], full,
                          iterations, opt.pole_limit_rad_s, notes)
    return dataclasses.replace(result, solve_time_s=time.perf_counter() - t0, notes=tuple(notes))


def _initial_grids(system: ExtendedSystem, structure: CopyStructure, gain: np.ndarray,
                   opt: SynthesisOptions, peaks: np.ndarray, peaks_d: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The NLP's continuous grid [rad/s] (log-spaced to 10 x the fastest closed-loop pole, with
    the warm start's peaks) and discrete grid (empty without ``opt.discrete``)."""
    loop = close_loop(system, *structure.controller(gain))
    top = 10 * np.abs(np.linalg.eigvals(loop[0])).max()
    grid = np.logspace(np.log10(opt.grid_min_rad_s), np.log10(max(top, 100.0)), opt.grid_points)
    grid = np.unique(np.r_[grid, peaks])
    grid_d = discrete_grid(np.r_[grid, peaks_d]) if opt.discrete else np.zeros(0)
    return grid, grid_d


def _verify_best(system: ExtendedSystem, structure: CopyStructure,
                 accepted: list[tuple[float, np.ndarray, float]], full: FullOrderResult,
                 iterations: int, pole_limit_rad_s: float, notes: list[str]) -> DesignResult:
    """The full verification (norm routine, inertia spread) of the best screened candidate of
    ``accepted`` (sweep norm, gain, NLP gamma; best last); an earlier one if it fails there.
    Each failure is appended to ``notes``."""
    result = None
    for _, g, gamma in reversed(accepted):
        result = verify_design(
            system, structure.controller(g), gamma, full.gamma_opt, 0.0, iterations, ()
        )
        if not check_design(result, pole_limit_rad_s):
            break
        notes.append(
            f"candidate with sweep norm {result.hinf_norm_sweep:.4g} fails: "
            + "; ".join(check_design(result, pole_limit_rad_s))
        )
    assert result is not None  # accepted is never empty
    return result


def _screen(
    system: ExtendedSystem, structure: CopyStructure, gain: np.ndarray, pole_limit_rad_s: float
) -> tuple[float, list[str], np.ndarray, np.ndarray]:
    """(continuous sweep norm, problems, continuous peaks, discrete peaks) of a candidate: the
    checks of ``check_design`` but the inertia spread, on dense sweeps instead of the norm
    routine (``verify_design`` runs both on the chosen design)."""

    controller = structure.controller(gain)
    none = np.zeros(0)
    pole = np.abs(np.linalg.eigvals(controller[0])).max()
    problems = [f"a controller pole at {pole:.1f} rad/s"] if pole > pole_limit_rad_s else []
    loop = close_loop(system, *controller)
    if np.linalg.eigvals(loop[0]).real.max() >= 0:
        return np.inf, [*problems, "the nominal closed loop is unstable"], none, none
    norm, peaks = sweep_peaks(loop, None)
    loop_d = discrete_loop(system, controller)
    if np.abs(np.linalg.eigvals(loop_d[0])).max() >= 1:
        return norm, [*problems, "the 1 kHz loop is unstable"], peaks, none
    norm_d, peaks_d = sweep_peaks(loop_d, SAMPLE_TIME_S)
    if abs(norm_d / norm - 1) > DISCRETE_RTOL:
        problems.append(f"the 1 kHz norm {norm_d:.4g} differs from {norm:.4g} by > 5 %")
    return norm, problems, peaks, peaks_d


def synthesize_reduced(
    system: ExtendedSystem,
    order: int = 12,
    pole_limit_rad_s: float = 2 * np.pi * 100,
    full: FullOrderResult | None = None,
) -> DesignResult:
    """The full-order optimum, fast modes residualized, balanced truncation to ``order``;
    verified like every design (gamma = its sweep norm). ``full``: if already known."""
    t0 = time.perf_counter()
    full = full or synthesize_full_order(system, cross_check_slycot=False)
    red = reduce_controller(
        full.A, full.B, full.C, full.D, order, WARM_START_POLE_FRACTION * pole_limit_rad_s
    )
    cl = close_loop(system, *red)
    if np.linalg.eigvals(cl[0]).real.max() >= 0:
        raise DesignError(
            f"the order-{order} reduction of the full-order controller does not "
            "stabilize the loop; raise the order or the pole limit"
        )
    gamma = sweep_norm(*cl)[0]
    return verify_design(
        system,
        red,
        gamma,
        reference_gamma=full.gamma_opt,
        solve_time_s=time.perf_counter() - t0,
        notes=(f"full order {full.order} at gamma {full.gamma:.4g}, reduced to {red[0].shape[0]}",),
    )
