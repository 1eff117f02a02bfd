"""The linearized plant against finite differences of the nonlinear dynamics, and the
patent's link-attitude structure."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.errors import ModelError
from exotraj.model import (
    ATTITUDE_MAP,
    Robot,
    case_study_plant,
    forward_dynamics,
    linearize,
    robot_from_xml,
)

#: Central differences of a smooth function with step h have truncation error O(h^2) ~ 1e-10
#: relative and round-off ~ eps/h ~ 1e-10: 1e-6 relative leaves a wide margin, as asked.
FD_STEP = 1e-5
FD_REL_TOL = 1e-6
POSTURES = {"standing": np.zeros(3), "squat": np.radians([20.0, -60.0, 70.0]),
            "lean": np.radians([5.0, -10.0, 40.0])}


def _fd_state_matrix(robot: Robot, q0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A and B of x' = f(x, tau) at (q0, 0, g(q0)) by central differences of aba."""
    n = robot.nq
    data = robot.model.createData()
    tau0 = pin.computeGeneralizedGravity(robot.model, data, q0)

    def f(x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        q, v = x[:n], x[n:]
        return np.concatenate([v, forward_dynamics(robot, q, v, tau, data)])

    x0 = np.concatenate([q0, np.zeros(n)])
    a = np.zeros((2 * n, 2 * n))
    for k in range(2 * n):
        e = np.zeros(2 * n)
        e[k] = FD_STEP
        a[:, k] = (f(x0 + e, tau0) - f(x0 - e, tau0)) / (2 * FD_STEP)
    b = np.zeros((2 * n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = FD_STEP
        b[:, k] = (f(x0, tau0 + e) - f(x0, tau0 - e)) / (2 * FD_STEP)
    return a, b


@pytest.mark.parametrize("posture", list(POSTURES), ids=str)
@pytest.mark.parametrize("name", ["sagittal", "frontal_right"])
def test_linearization_equals_finite_differences_of_aba(name: str, posture: str,
                                                        robots: dict) -> None:
    robot = robots[name]
    q0 = POSTURES[posture] if robot.nq == 3 else np.radians([3.0, -2.0, 4.0, 20.0, -30.0])
    plant = linearize(robot, q0)
    ss = plant.state_space()
    n = robot.nq
    a_fd, b_fd = _fd_state_matrix(robot, q0)
    a_lin = ss.A[:2 * n, :2 * n]
    b_lin = ss.B[:2 * n, n:]  # the patient torque C_o enters where the motor torque acts
    scale = np.abs(a_fd).max()
    np.testing.assert_allclose(a_lin, a_fd, rtol=FD_REL_TOL, atol=FD_REL_TOL * scale)
    np.testing.assert_allclose(b_lin, b_fd, rtol=FD_REL_TOL, atol=FD_REL_TOL * np.abs(b_fd).max())
    # The motor enters through its lag: tau_motor' = (u - tau_motor) / T.
    np.testing.assert_allclose(ss.A[2 * n:, 2 * n:], -np.eye(n) / plant.motor_time_constant_s)


@pytest.mark.parametrize("posture", list(POSTURES), ids=str)
def test_patent_structure_theta_equals_m_q_and_input_b(posture: str, robots: dict) -> None:
    """theta = M q, J = M^T M_j M, input B (C_m + C_o) with B = M^T ([0041]-[0043]); and the
    gravity stiffness mgb is diagonal in link attitudes (V = sum_i a_i cos q_i for a planar
    serial chain whose link COMs lie on the links)."""
    plant = linearize(robots["sagittal"], POSTURES[posture])
    link = plant.to_link_attitude()
    np.testing.assert_array_equal(link.M, ATTITUDE_MAP)
    np.testing.assert_array_equal(link.B, [[1, -1, 0], [0, 1, -1], [0, 0, 1]])
    rng = np.random.default_rng(0)
    tau = rng.normal(size=3)
    # The same torque gives the same motion in either coordinate set.
    theta_dd = np.linalg.solve(plant.mass_matrix, tau)
    q_dd = np.linalg.solve(link.J, link.B @ tau)
    np.testing.assert_allclose(link.M @ q_dd, theta_dd, rtol=1e-12, atol=1e-12)
    off_diagonal = link.mgb - np.diag(np.diag(link.mgb))
    assert np.abs(off_diagonal).max() < 1e-9 * np.abs(link.mgb).max()
    assert np.all(np.diag(link.mgb) > 0)  # every link topples: -mgb q destabilizes
    back = link.to_joint_space()
    np.testing.assert_allclose(back.mass_matrix, plant.mass_matrix, rtol=1e-12)


def test_paired_damping_is_the_patents_beta(robots: dict) -> None:
    """Two legs of 2.5 N m s/rad each: the patent's 5 N m s/rad per sagittal joint ([0062])."""
    np.testing.assert_allclose(linearize(robots["sagittal"]).damping, 5.0 * np.eye(3))


ROD_URDF = """<robot name="rods">
<link name="base"/>
{links}
</robot>"""


def _rod_link(i: int, mass: float, length: float, parent: str) -> str:
    inertia = mass * length**2 / 12.0
    z = 0.0 if i == 1 else length
    return f"""<link name="rod{i}"><inertial><origin xyz="0 0 {length / 2}"/>
<mass value="{mass}"/><inertia ixx="{inertia}" iyy="{inertia}" izz="1e-6" ixy="0" ixz="0"
iyz="0"/></inertial></link>
<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="rod{i}"/>
<origin xyz="0 0 {z}"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
<dynamics damping="0"/></joint>"""


def test_case_study_pendulum_equals_pinocchio_on_three_uniform_rods() -> None:
    """The [0062] plant (m = 10, 20, 50 kg, b = 0.6 m rods) computed two ways."""
    links = "\n".join(_rod_link(i + 1, m, 0.6, "base" if i == 0 else f"rod{i}")
                      for i, m in enumerate((10.0, 20.0, 50.0)))
    robot = robot_from_xml(ROD_URDF.format(links=links), "rods")
    link = linearize(robot).to_link_attitude()
    case = case_study_plant("pendulum")
    np.testing.assert_allclose(case.J, link.J, rtol=1e-12)
    np.testing.assert_allclose(case.mgb, link.mgb, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(case.J, [[26.4, 21.6, 9.0], [21.6, 20.4, 9.0], [9.0, 9.0, 6.0]],
                               rtol=1e-12)
    literal = case_study_plant("patent")
    np.testing.assert_allclose(np.diag(literal.J), [0.3, 0.6, 1.5])


def test_posture_outside_the_limits_is_refused(robots: dict) -> None:
    with pytest.raises(ModelError, match=r"knee_pitch = 20.00 deg is outside its range "
                                         r"-120.0..5.0 deg"):
        linearize(robots["sagittal"], np.radians([0.0, 20.0, 0.0]))
