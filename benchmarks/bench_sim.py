"""Real-time factor of the full closed loop against the bare Pinocchio RK4 loop, same model,
same run.

    python benchmarks/bench_sim.py [--duration-s T] [--repeats R]

The closed loop is ``exotraj.simulation.simulate`` (patient model, sensors, Kalman filter,
inhibitor, postural loop, primary law, feedforward, RK4 plant, logging) on the sit-stand cycle
with keyframe references. The bare loop is the same ``MultibodyPlant`` (``acceleration`` +
RK4 ``step``, 4 ``pin.aba`` per sample) with no controller: it replays the motor commands and
patient torques that the closed loop applied, restarting from the recorded state every
second so that the open-loop (unstable) chain stays on the same trajectory. Both are timed in
the same process, alternately, best of R (background load only inflates the worse runs).
Real-time factor = simulated time / wall time; the issue's target is a ratio >= 0.5.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from exotraj.model import Patient
from exotraj.protocol import load_exercise
from exotraj.simulation import (
    MultibodyPlant,
    SimulationProblem,
    SimulationResult,
    build_problem,
    simulate,
)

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


def main(duration_s: float | None = None, repeats: int = 3) -> dict[str, float]:
    """Measure and print both real-time factors and their ratio; returns them."""
    problem = prepare_problem(duration_s)
    simulated = problem.reference.n_samples * problem.reference.dt_s
    closed, bare = [], []
    for _ in range(repeats):
        result = simulate(problem)
        closed.append(result.real_time_factor)
        bare.append((result.n_samples - 1) * problem.reference.dt_s / bare_loop(problem, result))
    out = {
        "simulated_s": simulated,
        "closed_loop_real_time_factor": max(closed),
        "bare_rk4_real_time_factor": max(bare),
    }
    out["ratio"] = out["closed_loop_real_time_factor"] / out["bare_rk4_real_time_factor"]
    out["closed_loop_us_per_step"] = (
        1e3 * problem.reference.dt_s / out["closed_loop_real_time_factor"] * 1e3
    )
    out["bare_rk4_us_per_step"] = (
        1e3 * problem.reference.dt_s / out["bare_rk4_real_time_factor"] * 1e3
    )
    print(f"sit_stand_cycle, {simulated:.2f} s simulated at 1 kHz, best of {repeats}:")
    print(
        f"  closed loop   {out['closed_loop_real_time_factor']:7.1f}x real time "
        f"({out['closed_loop_us_per_step']:.1f} us per step)"
    )
    print(
        f"  bare RK4 loop {out['bare_rk4_real_time_factor']:7.1f}x real time "
        f"({out['bare_rk4_us_per_step']:.1f} us per step)"
    )
    print(f"  ratio {out['ratio']:.2f} (target >= 0.5)")
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=None)
    parser.add_argument("--repeats", type=int, default=3)
    cli = parser.parse_args()
    main(cli.duration_s, cli.repeats)
