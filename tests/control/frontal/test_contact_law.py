"""The double-stance law's fast form (``contact_law.contact_torque``: one RNEA, one M^-1, a
3x3 Cholesky) equals the textbook inverse dynamics on the contact manifold (M, h, two dense
solves) at random states; the 3x3 Cholesky equals ``np.linalg.solve``; the nearest design by
bisection is ``np.argmin`` of the distances, ties included."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.control.frontal.contact_law import contact_torque, solve_spd3
from exotraj.control.frontal.reference import nearest_index
from exotraj.model import Patient
from exotraj.model.frontal.dynamics import build_frontal_dynamics

#: The two forms are the same arithmetic in another order on a well-conditioned 5x5 mass
#: matrix and 3x3 Delassus matrix: they agree to round-off times the conditioning (~1e-14).
LAW_RTOL = 1e-12


def _textbook(dyn, q, v, a_des, fz):  # type: ignore[no-untyped-def]
    """M a_c + h + D v - J^T f, a_c = a_des - M^-1 J^T (J M^-1 J^T)^-1 (J a_des + gamma)."""
    model, data = dyn.model, dyn.data
    mass = dyn.mass_matrix(q)
    h = pin.nonLinearEffects(model, data, q, v)
    jac = dyn.foot_jacobian(q)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    gamma = pin.getFrameClassicalAcceleration(
        model, data, dyn.foot_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
    minv_jt = np.linalg.solve(mass, jac.T)
    a_c = a_des - minv_jt @ np.linalg.solve(jac @ minv_jt, jac @ a_des + gamma)
    return mass @ a_c + h + dyn.damping * v - jac.T @ np.array([0.0, 0.0, fz])


@pytest.mark.parametrize("stance", ["right", "left"])
def test_contact_torque_is_the_textbook_law(stance: str) -> None:
    dyn = build_frontal_dynamics(Patient(), None, stance)
    rng = np.random.default_rng(11)
    for _ in range(20):
        q, v = rng.normal(0, 0.2, 5), rng.normal(0, 0.5, 5)
        a_des, fz = rng.normal(0, 2.0, 5), float(rng.uniform(-20.0, 400.0))
        expected = _textbook(dyn, q, v, a_des, fz)
        got = contact_torque(dyn, q, v, a_des, fz)
        assert np.max(np.abs(got - expected)) <= LAW_RTOL * np.max(np.abs(expected))


def test_contact_torque_realises_the_projected_acceleration() -> None:
    """Physics: under that torque (and the foot's force) the chain moves with J a = -gamma,
    and the force on the foot is the commanded one: the exact KKT solve of the plant with the
    foot held on its anchor, at rest on the constraint (v with J v = 0, no drift)."""
    dyn = build_frontal_dynamics(Patient())
    rng = np.random.default_rng(12)
    q = rng.normal(0, 0.2, 5)
    dyn.set_anchor(dyn.foot_position(q))
    jac = dyn.foot_jacobian(q)
    v = np.linalg.svd(jac)[2][-1] * 0.3  # in the null space of J
    a_des, fz = rng.normal(0, 2.0, 5), 150.0
    tau = contact_torque(dyn, q, v, a_des, fz)
    a, force = dyn.kkt_acceleration(q, v, tau - dyn.damping * v, np.array([0, 1, 2]))
    assert np.allclose(force, [0.0, 0.0, fz], rtol=0.0, atol=1e-8 * fz)
    pin.forwardKinematics(dyn.model, dyn.data, q, v, np.zeros(5))
    gamma = pin.getFrameClassicalAcceleration(
        dyn.model, dyn.data, dyn.foot_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
    assert np.allclose(jac @ a, -gamma, rtol=0.0, atol=1e-9)


def test_solve_spd3_is_the_dense_solve() -> None:
    rng = np.random.default_rng(13)
    for _ in range(50):
        root = rng.normal(size=(3, 3))
        a = root @ root.T + 0.1 * np.eye(3)
        b = rng.normal(size=3)
        expected = np.linalg.solve(a, b)
        got = np.array(solve_spd3(a.tolist(), b.tolist()))
        assert np.max(np.abs(got - expected)) <= 1e-12 * np.linalg.cond(a) * np.max(
            np.abs(expected))


def test_nearest_index_is_argmin_of_the_distance() -> None:
    rng = np.random.default_rng(14)
    times = sorted(np.round(rng.uniform(0.0, 10.0, 40), 1).tolist())  # with repeats
    probes = [*rng.uniform(-1.0, 11.0, 500).tolist(), *times,
              *[(a + b) / 2.0 for a, b in zip(times, times[1:], strict=False)]]
    for t in probes:
        assert nearest_index(times, t) == int(np.argmin(np.abs(np.array(times) - t)))
