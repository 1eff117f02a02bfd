"""The default admittance law takes the device's motor lag.

The PD's error loop with the lag T between command and torque is stable for the default
0.01 s motor and unstable for a slow one; the eigenvalue test of ``lagged_loop_abscissa`` is
checked against an independent time-domain run of the same lagged loop (explicit integration,
1 ms steps, a 1 mrad initial error), and against Routh-Hurwitz's gravity-free bound
omega T < 2 zeta (the lag destabilizes the loop before it: gravity acts at once, its
cancellation in K_p one lag late). The simulation's law is designed for its device's lag.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotraj.control import AdmittanceDesign, design_admittance_controller, pd_gains
from exotraj.control.sagittal.primary import lagged_loop_abscissa
from exotraj.errors import DesignError
from exotraj.model import Exoskeleton, Patient, linearize
from exotraj.protocol import load_exercise
from exotraj.simulation.sagittal.problem import SimulationSettings, build_controllers
from exotraj.simulation.sagittal.scenarios import build_problem


def _error_growth(robot, design: AdmittanceDesign, duration_s: float = 4.0) -> float:
    """|theta| at the end over |theta| at the start of the lagged loop from a 1 mrad error."""
    kp, kd = pd_gains(robot, design)
    plant = linearize(robot, None, design.motor_time_constant_s)
    m_inv, lag = np.linalg.inv(plant.mass_matrix), design.motor_time_constant_s
    theta, rate, torque = np.full(robot.nq, 1e-3), np.zeros(robot.nq), np.zeros(robot.nq)
    start, dt = np.linalg.norm(theta), 1e-4
    for _ in range(int(duration_s / dt)):
        accel = m_inv @ (torque - plant.gravity_stiffness @ theta - plant.damping @ rate)
        torque = torque + dt * (-kp @ theta - kd @ rate - torque) / lag
        theta, rate = theta + dt * rate, rate + dt * accel
    return float(np.linalg.norm(theta) / start)


@pytest.mark.parametrize("lag_s", [0.01, 0.02, 0.06])
def test_lagged_loop_stability_matches_a_time_domain_run(robots: dict, lag_s: float) -> None:
    robot = robots["sagittal"]
    design = AdmittanceDesign(motor_time_constant_s=lag_s)
    kp, kd = pd_gains(robot, design)
    abscissa = lagged_loop_abscissa(robot, design, kp, kd)
    growth = _error_growth(robot, design)
    assert (abscissa < 0) == (growth < 1.0), (abscissa, growth)
    # below the gravity-free Routh bound, yet unstable at 0.06 s: gravity matters
    assert design.bandwidth_rad_s * lag_s < 2 * design.damping_ratio
    k, beta = np.full(3, 150.0), np.full(3, 30.0)
    if abscissa < 0:
        design_admittance_controller(robot, k, beta, design)
    else:
        with pytest.raises(DesignError, match=f"{lag_s:g} s motor lag"):
            design_admittance_controller(robot, k, beta, design)


def test_the_simulation_designs_for_its_device_lag() -> None:
    slow = dataclasses.replace(Exoskeleton(), motor_time_constant_s=0.06)
    problem = build_problem(load_exercise("limits_of_equilibrium"), Patient(1.75, 75.0), "nominal",
                            "keyframe", exoskeleton=slow)
    assert problem.motor_time_constant_s == 0.06
    with pytest.raises(DesignError, match="0.06 s motor lag"):
        build_controllers(problem, SimulationSettings())
    fine = dataclasses.replace(problem, motor_time_constant_s=0.02)
    build_controllers(fine, SimulationSettings())
