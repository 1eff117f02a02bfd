"""The simulator's plant against independent references: the multibody ZMP of the CasADi
model, Pinocchio's RNEA wrench, and a ten times finer integration of the same inputs."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from exotraj.model import GRAVITY_M_S2, SymbolicModel
from exotraj.simulation import MultibodyPlant

#: Two exact computations of the same quantity in double precision [m].
ZMP_EXACT_TOL_M = 1e-9
#: RK4 at 1 ms vs 0.1 ms over 1 s of the unstable (toppling) chain, same held inputs: the
#: 1 ms error is O(h^4) ~ 1e-10 per unit time, amplified by e^(4 t) at most; 1e-6 rad is the
#: encoder noise's hundredth and far above round-off.
INTEGRATION_TOL_RAD = 1e-6
SAMPLES = range(0, 2000, 97)


def _accelerations(result, robot):  # type: ignore[no-untyped-def]
    data = robot.model.createData()
    tau = result.motor_torque_nm + result.patient_torque_nm + result.external_torque_nm
    return np.array([pin.aba(robot.model, data, result.angle_rad[k], result.velocity_rad_s[k],
                             tau[k] - robot.damping_nms_rad * result.velocity_rad_s[k])
                     for k in range(result.n_samples)])


def test_zmp_from_the_dynamics_equals_the_multibody_zmp(scenario_run) -> None:
    """The recorded ZMP equals the CasADi momentum-rate CoP at the same (q, v, a)."""
    from tests.simulation.conftest import problem

    result = scenario_run("ankle_push", posture_control=False)
    robot = problem("ankle_push").robot
    zmp = SymbolicModel(robot).zmp
    acc = _accelerations(result, robot)
    for k in SAMPLES:
        if k >= result.n_samples:
            break
        p = float(np.array(zmp(result.angle_rad[k], result.velocity_rad_s[k], acc[k])[0])[0, 0])
        assert abs(p - result.zmp_x_m[k, 0]) < ZMP_EXACT_TOL_M


def test_zmp_is_minus_the_ankle_torque_over_the_vertical_force(scenario_run) -> None:
    """p = -(C_m1 + C_o1 + t_1 - beta_1 theta'_1 + z_A F_x - m_f g x_f) / F_z exactly, with F
    from Pinocchio's RNEA wrench through the ankle plus the feet's weight; the patent's
    -(C_m1 + C_o1)/F_z ([0102]) differs by exactly the three terms it leaves out."""
    from tests.simulation.conftest import problem

    result = scenario_run("ankle_push", posture_control=False)
    robot = problem("ankle_push").robot
    data = robot.model.createData()
    acc = _accelerations(result, robot)
    z_a = robot.model.jointPlacements[1].translation[2]
    feet = robot.fixed_mass_kg * GRAVITY_M_S2
    x_f = robot.fixed_com_m[0]
    for k in SAMPLES:
        if k >= result.n_samples:
            break
        q, v = result.angle_rad[k], result.velocity_rad_s[k]
        pin.rnea(robot.model, data, q, v, acc[k])
        pin.forwardKinematics(robot.model, data, q)
        force = data.oMi[1].act(data.f[1]).linear + np.array([0.0, 0.0, feet])
        ankle = (result.motor_torque_nm[k, 0] + result.patient_torque_nm[k, 0]
                 + result.external_torque_nm[k, 0])
        left_out = -robot.damping_nms_rad[0] * v[0] + z_a * force[0] - feet * x_f
        p = -(ankle + left_out) / force[2]
        assert abs(p - result.zmp_x_m[k, 0]) < ZMP_EXACT_TOL_M
        assert abs(result.ground_force_n[k, 1] - force[2]) < 1e-6
        patent = -ankle / force[2]
        assert abs((patent - p) - left_out / force[2]) < ZMP_EXACT_TOL_M


def test_integration_agrees_with_a_ten_times_finer_step(scenario_run) -> None:
    """Replaying the run's held commands (recovered exactly from the motor lag) and patient
    torques with RK4 at 0.1 ms gives the same trajectory as the simulator's 1 ms."""
    from tests.simulation.conftest import problem

    result = scenario_run("ankle_push", posture_control=True)
    prob = problem("ankle_push")
    robot, tau_m = prob.robot, prob.motor_time_constant_s
    dt, n = 1e-3, 1000
    decay = np.exp(-dt / tau_m)
    motor = result.motor_torque_nm
    command = (motor[1:n + 1] - decay * motor[:n]) / (1.0 - decay)
    other = result.patient_torque_nm + result.external_torque_nm
    fine = MultibodyPlant(robot, tau_m, dt / 10)
    q, v, m = (np.array(a[0]) for a in (result.angle_rad, result.velocity_rad_s, motor))
    for k in range(n):
        for _ in range(10):
            a = fine.acceleration(q, v, m + other[k])
            q, v, m = fine.step(q, v, m, command[k], other[k], a)
    assert np.max(np.abs(q - result.angle_rad[n])) < INTEGRATION_TOL_RAD
    assert np.max(np.abs(v - result.velocity_rad_s[n])) < 100 * INTEGRATION_TOL_RAD
