"""Real-time factor of the full closed loops of both planes against the bare Pinocchio RK4 loop
of the same model, same run, side by side.

    python benchmarks/bench_sim.py [--duration-s T] [--repeats R]

Sagittal: the closed loop is ``exotraj.simulation.simulate`` (patient model, sensors, Kalman
filter, inhibitor, postural loop, primary law, feedforward, RK4 plant, logging) on the
sit-stand cycle with keyframe references; the bare loop the same ``MultibodyPlant``
(``acceleration`` + RK4 ``step``, 4 ``pin.aba`` per sample) with no controller.
Frontal: the closed loop is ``run_frontal`` (``simulate_plan`` of ``step_machine``, nominal,
EMG noise seed 0, as ``exotraj check``: inhibitor, gain-scheduled law, admittance, unilateral
contact, RK4 plant, logging; the plan and the LQR schedule made before the clock starts); the
bare loop the same ``FrontalDynamics.step`` (4 ``constraintDynamics`` per double-stance
sample, 4 ``pin.aba`` per single-stance sample) with no controller, in the recorded contact
mode. Each bare loop replays the motor commands and external torques that its closed loop
applied, restarting from the recorded state every second so that the open-loop (unstable)
chain stays on the same trajectory. All are timed in the same process, alternately, best of R
(background load only inflates the worse runs). Real-time factor = simulated time / wall
time; the issue's targets are ratios >= 0.7 (sagittal) and >= 0.5 (frontal).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from exotraj.model import Patient
from exotraj.model.frontal.dynamics import STEP_S, build_frontal_dynamics
from exotraj.protocol import load_exercise
from exotraj.reference.plan import Plan, plan_protocol
from exotraj.simulation import (
    MultibodyPlant,
    SimulationProblem,
    SimulationResult,
    build_problem,
    simulate,
)
from exotraj.simulation.frontal.result import FrontalResult
from exotraj.simulation.frontal.scenarios import simulate_plan

#: Replay restarts from the recorded state this often [samples] (1 s at 1 kHz).
RESTART_SAMPLES = 1000


def prepare_problem(duration_s: float | None = None) -> SimulationProblem:
    """The sit-stand cycle (keyframe references), cut to ``duration_s`` [s] if given."""
    problem = build_problem(load_exercise("sit_stand_cycle"), Patient(), "nominal", "keyframe")
    if duration_s is None:
        return problem
    ref = problem.reference
    m = min(ref.n_samples, int(round(duration_s / ref.dt_s)) + 1)
    cut = {
        name: getattr(ref, name)[:m]
        for name in (
            "time_s",
            "angle_rad",
            "velocity_rad_s",
            "acceleration_rad_s2",
            "com_x_m",
            "com_vel_x_m_s",
            "zmp_ref_x_m",
            "zmp_plan_x_m",
        )
    }
    return dataclasses.replace(problem, reference=dataclasses.replace(ref, **cut))


def bare_loop(problem: SimulationProblem, result: SimulationResult) -> float:
    """Wall time [s] of the plant alone replaying ``result``'s inputs (module docstring)."""
    plant = MultibodyPlant(problem.robot, problem.motor_time_constant_s, problem.reference.dt_s)
    decay = np.exp(-problem.reference.dt_s / problem.motor_time_constant_s)
    motor = result.motor_torque_nm
    n = result.n_samples - 1
    commands = (motor[1:] - decay * motor[:-1]) / (1.0 - decay)
    other = result.patient_torque_nm + result.external_torque_nm
    angles, velocities = result.angle_rad, result.velocity_rad_s
    start = time.perf_counter()
    q, v, m = angles[0].copy(), velocities[0].copy(), motor[0].copy()
    for k in range(n):
        if k % RESTART_SAMPLES == 0:
            q, v, m = angles[k].copy(), velocities[k].copy(), motor[k].copy()
        a = plant.acceleration(q, v, m + other[k])
        q, v, m = plant.step(q, v, m, commands[k], other[k], a)
    return time.perf_counter() - start


def frontal_bare_loop(plan: Plan, result: FrontalResult) -> float:
    """Wall time [s] of ``FrontalDynamics.step`` alone replaying ``result``'s inputs in its
    contact modes (module docstring)."""
    dyn = build_frontal_dynamics(plan.patient, None, plan.protocol.stance or "right")
    x = STEP_S / dyn.motor_time_constant_s  # RK4 of the lag: tau+ = tau + (1 - R)(u - tau)
    gain = x - x**2 / 2.0 + x**3 / 6.0 - x**4 / 24.0
    motor = result.motor_torque_nm
    commands = motor[:-1] + (motor[1:] - motor[:-1]) / gain
    external = np.zeros_like(motor)
    external[:, 0] = result.disturbance_nm
    double = np.array([s == "double" for s in result.stance])
    angles, velocities, foot = result.angle_rad, result.velocity_rad_s, result.foot_m
    start = time.perf_counter()
    q, v, m = angles[0].copy(), velocities[0].copy(), motor[0].copy()
    for k in range(result.n_samples - 1):
        if k % RESTART_SAMPLES == 0:
            q, v, m = angles[k].copy(), velocities[k].copy(), motor[k].copy()
        if double[k] and (k == 0 or not double[k - 1] or k % RESTART_SAMPLES == 0):
            dyn.set_anchor(foot[k] * np.array([1.0, 1.0, 0.0]))
        q, v, m = dyn.step(q, v, m, commands[k], external[k], bool(double[k]))
    return time.perf_counter() - start


def frontal_plan() -> Plan:
    """The step machine planned for the default patient (the passive stance ankle)."""
    return plan_protocol(load_exercise("step_machine"), Patient())


def _factors(closed: list[float], bare: list[float], step_s: float) -> dict[str, float]:
    out = {"closed_loop_real_time_factor": max(closed), "bare_rk4_real_time_factor": max(bare)}
    out["ratio"] = out["closed_loop_real_time_factor"] / out["bare_rk4_real_time_factor"]
    out["closed_loop_us_per_step"] = 1e6 * step_s / out["closed_loop_real_time_factor"]
    out["bare_rk4_us_per_step"] = 1e6 * step_s / out["bare_rk4_real_time_factor"]
    return out


def main(duration_s: float | None = None, repeats: int = 3,
         plan: Plan | None = None) -> dict[str, float]:
    """Measure and print both planes' real-time factors and their ratios to the bare loops
    (``plan``: the frontal step machine's, planned here if None); returns them (the sagittal
    plane's under their plain names, the frontal's prefixed ``frontal_``)."""
    problem = prepare_problem(duration_s)
    plan = plan or frontal_plan()
    dt = problem.reference.dt_s
    closed, bare, f_closed, f_bare = [], [], [], []
    for _ in range(repeats):
        result = simulate(problem)
        closed.append(result.real_time_factor)
        bare.append((result.n_samples - 1) * dt / bare_loop(problem, result))
        run = simulate_plan(plan, "nominal", seed=0, duration_s=duration_s)
        simulated = (run.n_samples - 1) * STEP_S
        f_closed.append(simulated / run.wall_time_s)
        f_bare.append(simulated / frontal_bare_loop(plan, run))
    out = {"simulated_s": problem.reference.n_samples * dt, "frontal_simulated_s": simulated}
    out |= _factors(closed, bare, dt)
    out |= {f"frontal_{k}": x for k, x in _factors(f_closed, f_bare, STEP_S).items()}
    print(f"1 kHz, best of {repeats}: sit_stand_cycle {out['simulated_s']:.2f} s (sagittal), "
          f"step_machine {simulated:.2f} s (frontal)")
    print(f"  {'':14s}{'sagittal':>28s}{'frontal':>28s}")
    for label, key in (("closed loop", "closed_loop"), ("bare RK4 loop", "bare_rk4")):
        cells = [f"{out[p + key + '_real_time_factor']:7.1f}x ({out[p + key + '_us_per_step']:6.1f}"
                 " us/step)" for p in ("", "frontal_")]
        print(f"  {label:14s}{cells[0]:>28s}{cells[1]:>28s}")
    print(f"  {'ratio':14s}{out['ratio']:>19.2f} (>= 0.7){out['frontal_ratio']:>19.2f} (>= 0.5)")
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=None)
    parser.add_argument("--repeats", type=int, default=3)
    cli = parser.parse_args()
    main(cli.duration_s, cli.repeats)
