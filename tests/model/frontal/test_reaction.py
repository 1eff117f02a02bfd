"""``FrontalDynamics.ground_reaction`` (one centroidal call, scalar arithmetic) equals the
straightforward reaction: the RNEA root wrench after a full kinematics pass, ``Robot.com``
and its Jacobian, the foot's placement; at rest it is the weight under the COG (statics)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.model import Patient
from exotraj.model.frontal.dynamics import GRAVITY_M_S2, REACTION_VALUES, build_frontal_dynamics

#: Two orders of the same arithmetic (root wrench vs centroidal momentum rate): round-off.
REACTION_RTOL = 1e-12


def _straightforward(dyn, q, v, a, contact_n):  # type: ignore[no-untyped-def]
    model, data, robot = dyn.model, dyn.data, dyn.robot
    pin.forwardKinematics(model, data, q, v, a)
    pin.rnea(model, data, q, v, a)
    wrench = data.oMi[1].act(data.f[1])
    weight = np.array([0.0, 0.0, robot.fixed_mass_kg * GRAVITY_M_S2])
    force = wrench.linear + weight
    moment = wrench.angular + np.cross(robot.fixed_com_m, weight)
    point = dyn.foot_position(q)
    s_force, s_moment = force - contact_n, moment - np.cross(point, contact_n)
    return {
        "zmp": np.array([-moment[1] / force[2], moment[0] / force[2]]),
        "stance_zmp": np.array([-s_moment[1] / s_force[2], s_moment[0] / s_force[2]]),
        "stance_fz": s_force[2], "foot": point, "com": dyn.com(q),
        "com_velocity": dyn.com_velocity(q, v),
    }


def _close(got, expected) -> bool:  # type: ignore[no-untyped-def]
    got, expected = np.asarray(got), np.asarray(expected)
    return bool(np.max(np.abs(got - expected)) <= REACTION_RTOL * max(np.max(np.abs(expected)),
                                                                       1.0))


@pytest.mark.parametrize("double", [True, False])
def test_ground_reaction_is_the_root_wrench(double: bool) -> None:
    dyn = build_frontal_dynamics(Patient())
    rng = np.random.default_rng(21)
    for _ in range(10):
        q, v, tau = rng.normal(0, 0.2, 5), rng.normal(0, 0.5, 5), rng.normal(0, 30, 5)
        a, force = dyn.acceleration(q, v, tau, double)
        got = dyn.ground_reaction(q, v, a, force)
        ref = _straightforward(dyn, q, v, a, force)
        assert _close(got.zmp_m, ref["zmp"]) and _close(got.stance_zmp_m, ref["stance_zmp"])
        assert _close(got.stance_fz_n, ref["stance_fz"]) and got.free_fz_n == force[2]
        assert _close(got.foot_m, ref["foot"]) and _close(got.com_m, ref["com"])
        assert _close(got.com_velocity_m_s, ref["com_velocity"])
        values = dyn.ground_reaction_values(q, v, a, force)
        assert len(values) == len(REACTION_VALUES)


def test_at_rest_the_reaction_is_the_weight_under_the_cog() -> None:
    dyn = build_frontal_dynamics(Patient())
    q = np.random.default_rng(22).normal(0, 0.1, 5)
    zero = np.zeros(5)
    got = dyn.ground_reaction(q, zero, zero, np.zeros(3))
    assert np.allclose(got.zmp_m, got.com_m[:2], rtol=0.0, atol=1e-12)
    weight = dyn.robot.total_mass_kg * GRAVITY_M_S2
    assert abs(got.stance_fz_n - weight) <= 1e-9 * weight
    assert np.array_equal(got.com_velocity_m_s, np.zeros(3))

