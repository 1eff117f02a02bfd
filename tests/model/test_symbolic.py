"""CasADi expressions built from the Pinocchio model equal Pinocchio's own numbers."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.model import Robot

#: Both sides evaluate the same kinematic tree in double precision; the differences are a few
#: ulps of quantities of order 1 (m) to 1e3 (N m), so 1e-10 absolute is ample and still tight.
EXACT_TOL = 1e-10
N_CONFIGURATIONS = 100
MODELS = ("sagittal", "frontal_right", "frontal_left")
FRAMES = {"sagittal": ("shoulder", "trunk"), "frontal_right": ("left_foot", "pelvis"),
          "frontal_left": ("right_foot", "pelvis")}


def _configurations(robot: Robot, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [robot.random_configuration(rng) for _ in range(N_CONFIGURATIONS)]


@pytest.mark.parametrize("name", MODELS)
def test_com_and_jacobian_equal_pinocchio(name: str, robots: dict, symbolic: dict) -> None:
    robot, sym = robots[name], symbolic[name]
    data = robot.model.createData()
    for q in _configurations(robot, seed=1):
        # Pinocchio's moving-body COG, extended with the welded feet (the documented choice).
        moving = pin.centerOfMass(robot.model, data, q)
        m_moving = data.mass[0]
        expected = (m_moving * moving + robot.fixed_mass_kg * robot.fixed_com_m) / (
            m_moving + robot.fixed_mass_kg)
        np.testing.assert_allclose(np.array(sym.com(q)).ravel(), expected, atol=EXACT_TOL)
        jac = pin.jacobianCenterOfMass(robot.model, data, q) * m_moving / robot.total_mass_kg
        np.testing.assert_allclose(np.array(sym.com_jacobian(q)), jac, atol=EXACT_TOL)


@pytest.mark.parametrize("name", MODELS)
def test_generalized_gravity_equals_pinocchio(name: str, robots: dict, symbolic: dict) -> None:
    robot, sym = robots[name], symbolic[name]
    data = robot.model.createData()
    for q in _configurations(robot, seed=2):
        expected = pin.computeGeneralizedGravity(robot.model, data, q)
        np.testing.assert_allclose(np.array(sym.gravity(q)).ravel(), expected, atol=EXACT_TOL)


@pytest.mark.parametrize("name", MODELS)
def test_frame_positions_and_jacobians_equal_pinocchio(name: str, robots: dict,
                                                       symbolic: dict) -> None:
    robot, sym = robots[name], symbolic[name]
    data = robot.model.createData()
    for frame in FRAMES[name]:
        position, jacobian = sym.frame_position(frame)
        fid = robot.frame_id(frame)
        for q in _configurations(robot, seed=3):
            pin.computeJointJacobians(robot.model, data, q)
            pin.updateFramePlacements(robot.model, data)
            expected = data.oMf[fid].translation
            np.testing.assert_allclose(np.array(position(q)).ravel(), expected, atol=EXACT_TOL)
            jac = pin.getFrameJacobian(robot.model, data, fid,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            np.testing.assert_allclose(np.array(jacobian(q)), jac, atol=EXACT_TOL)


@pytest.mark.parametrize("name", MODELS)
def test_zmp_equals_the_ground_reaction_from_rnea(name: str, robots: dict,
                                                  symbolic: dict) -> None:
    """The CoP on the floor from the CasADi momentum rates equals the one of Pinocchio's RNEA
    wrench through the first joint plus the weight of the welded feet."""
    robot, sym = robots[name], symbolic[name]
    data = robot.model.createData()
    rng = np.random.default_rng(4)
    weight = np.array([0.0, 0.0, robot.fixed_mass_kg * 9.81])
    for q in _configurations(robot, seed=4):
        v, a = rng.normal(size=robot.nq), rng.normal(size=robot.nq)
        pin.forwardKinematics(robot.model, data, q, v, a)
        pin.rnea(robot.model, data, q, v, a)
        wrench = data.oMi[1].act(data.f[1])
        force = wrench.linear + weight
        moment = wrench.angular + np.cross(robot.fixed_com_m, weight)
        zmp, f_sym, n_sym, tau = sym.zmp(q, v, a)
        np.testing.assert_allclose(np.array(tau).ravel(), pin.rnea(robot.model, data, q, v, a),
                                   rtol=EXACT_TOL, atol=1e-8)
        # An independent route: the rates of change of momentum of every body.
        zmp_2, f_2, n_2 = sym.zmp_momentum(q, v, a)
        np.testing.assert_allclose(np.array(f_2).ravel(), force, atol=EXACT_TOL)
        np.testing.assert_allclose(np.array(n_2).ravel(), moment, atol=EXACT_TOL)
        np.testing.assert_allclose(np.array(f_sym).ravel(), force, atol=EXACT_TOL)
        np.testing.assert_allclose(np.array(n_sym).ravel(), moment, atol=EXACT_TOL)
        np.testing.assert_allclose(np.array(zmp).ravel(),
                                   [-moment[1] / force[2], moment[0] / force[2]], atol=EXACT_TOL)


def test_static_zmp_is_below_the_cog(robots: dict, symbolic: dict) -> None:
    """At rest the ground reaction passes through the whole-body COG ([0098])."""
    robot, sym = robots["sagittal"], symbolic["sagittal"]
    zero = np.zeros(robot.nq)
    for q in _configurations(robot, seed=5)[:20]:
        zmp = np.array(sym.zmp(q, zero, zero)[0]).ravel()
        np.testing.assert_allclose(zmp, robot.com(q)[:2], atol=EXACT_TOL)


def test_link_attitudes_are_the_world_pitch_of_each_link(robots: dict, symbolic: dict) -> None:
    """q = link attitudes ([0024]): q_i equals the pitch of link i in the world (Pinocchio)."""
    robot, sym = robots["sagittal"], symbolic["sagittal"]
    data = robot.model.createData()
    for theta in _configurations(robot, seed=6)[:20]:
        pin.forwardKinematics(robot.model, data, theta)
        pitch = [np.arctan2(data.oMi[i].rotation[0, 2], data.oMi[i].rotation[2, 2])
                 for i in (1, 2, 3)]
        q = np.array(sym.link_attitudes(theta)).ravel()
        np.testing.assert_allclose(np.angle(np.exp(1j * (q - pitch))), 0.0, atol=EXACT_TOL)


def test_fast_path_equals_the_function_call(robots: dict, symbolic: dict) -> None:
    robot, sym = robots["frontal_right"], symbolic["frontal_right"]
    fast_jac = sym.fast(sym.com_jacobian)
    fast_zmp = sym.fast(sym.zmp)
    rng = np.random.default_rng(7)
    for q in _configurations(robot, seed=7)[:10]:
        v, a = rng.normal(size=robot.nq), rng.normal(size=robot.nq)
        np.testing.assert_array_equal(fast_jac(q), np.array(sym.com_jacobian(q)))
        np.testing.assert_array_equal(fast_zmp(q, v, a), np.array(sym.zmp(q, v, a)[0]).ravel())
        assert len(fast_zmp.outputs()) == 4


def test_unknown_frame_is_a_clear_error(symbolic: dict) -> None:
    from exotraj.errors import ModelError

    with pytest.raises(ModelError, match="no frame 'toe'.*frames are"):
        symbolic["sagittal"].frame_position("toe")


@pytest.mark.parametrize("name", MODELS)
def test_inverse_dynamics_equals_rnea_and_crba(name: str, robots: dict, symbolic: dict) -> None:
    robot, sym = robots[name], symbolic[name]
    data = robot.model.createData()
    rng = np.random.default_rng(8)
    for q in _configurations(robot, seed=8)[:30]:
        v, a = rng.normal(size=robot.nq), rng.normal(size=robot.nq)
        tau, mass = sym.inverse_dynamics(q, v, a)
        # Torques reach ~1e3 N m: 1e-10 relative is ~1e-7 absolute.
        np.testing.assert_allclose(np.array(tau).ravel(), pin.rnea(robot.model, data, q, v, a),
                                   rtol=EXACT_TOL, atol=1e-8)
        crba = pin.crba(robot.model, data, q)
        crba = np.triu(crba) + np.triu(crba, 1).T
        np.testing.assert_allclose(np.array(mass), crba, atol=EXACT_TOL)
