"""``FrontalDynamics.step`` is the classical RK4 of ``derivative`` to the last bit, with or
without the first stage's accelerations handed in (the loop's saving of a dynamics call), in
both contact modes; ``mass_matrix`` is the symmetric ``pin.crba``."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.model import Patient
from exotraj.model.frontal.dynamics import STEP_S, build_frontal_dynamics


def _textbook_rk4(dyn, q, v, m, u, ext, double):  # type: ignore[no-untyped-def]
    k1 = dyn.derivative(q, v, m, u, ext, double)
    k2 = dyn.derivative(*(x + 0.5 * STEP_S * k for x, k in zip((q, v, m), k1, strict=True)),
                        u, ext, double)
    k3 = dyn.derivative(*(x + 0.5 * STEP_S * k for x, k in zip((q, v, m), k2, strict=True)),
                        u, ext, double)
    k4 = dyn.derivative(*(x + STEP_S * k for x, k in zip((q, v, m), k3, strict=True)),
                        u, ext, double)
    return [x + STEP_S / 6.0 * (a + 2.0 * b + 2.0 * c + d)
            for x, a, b, c, d in zip((q, v, m), k1, k2, k3, k4, strict=True)]


@pytest.mark.parametrize("double", [True, False])
def test_step_is_rk4_of_the_derivative_exactly(double) -> None:
    dyn = build_frontal_dynamics(Patient())
    rng = np.random.default_rng(4)
    for _ in range(3):
        q, v = rng.normal(0, 0.1, 5), rng.normal(0, 0.5, 5)
        m, u, ext = rng.normal(0, 20, 5), rng.normal(0, 400, 5), rng.normal(0, 5, 5)
        dyn.set_anchor(dyn.foot_position(q) * np.array([1.0, 1.0, 0.0]))
        expected = _textbook_rk4(dyn, q, v, m, u, ext, double)
        a1, _ = dyn.acceleration(q, v, m + ext, double)
        for got in (dyn.step(q, v, m, u, ext, double), dyn.step(q, v, m, u, ext, double,
                                                                 a_start=a1)):
            for x, y in zip(got, expected, strict=True):
                assert np.array_equal(x, y)


def test_mass_matrix_is_the_symmetric_crba() -> None:
    dyn = build_frontal_dynamics(Patient())
    q = np.random.default_rng(5).normal(0, 0.2, 5)
    full = pin.crba(dyn.model, dyn.data, q)
    full = np.triu(full) + np.triu(full, 1).T
    assert np.array_equal(dyn.mass_matrix(q), full)


def test_the_vertical_guide_is_the_dense_kkt_solve() -> None:
    """Single stance with the ``vertical`` binding: the Schur-complement solve of the guide
    (``FrontalDynamics.acceleration``) equals the dense KKT system on the foot's x and y
    (``kkt_acceleration``) to round-off (two orders of the same arithmetic), anchor off the
    foot included (the Baumgarte terms)."""
    dyn = build_frontal_dynamics(Patient(), binding="vertical")
    rng = np.random.default_rng(6)
    for _ in range(20):
        q, v, tau = rng.normal(0, 0.2, 5), rng.normal(0, 0.5, 5), rng.normal(0, 30, 5)
        dyn.set_anchor(dyn.foot_position(q + rng.normal(0, 0.01, 5)) * np.array([1.0, 1.0, 0.0]))
        a, force = dyn.acceleration(q, v, tau, False)
        a_kkt, force_kkt = dyn.kkt_acceleration(q, v, tau - dyn.damping * v, np.array([0, 1]))
        assert np.max(np.abs(a - a_kkt)) <= 1e-12 * np.max(np.abs(a_kkt))
        assert np.max(np.abs(force - force_kkt)) <= 1e-12 * np.max(np.abs(force_kkt))
        assert force[2] == 0.0
