"""The cart-table model of [0101]: discretization, simulation, lifted matrices."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from exotraj.errors import PatientError
from exotraj.model.linear_plant import GRAVITY_M_S2
from exotraj.reference.cart_table import (
    CartTable,
    discretize_cart_table,
    lift_cart_table,
    simulate_cart_table,
)

#: The zero-order-hold discretization is exact (finite series): only rounding remains.
EXACT_TOL = 1e-12
#: Cumulative sums vs the A, B recursion over 500 samples: rounding grows with the sample count.
RECURSION_TOL = 1e-10

CASES = [(1.0, 0.005), (0.8, 0.01), (1.2, 0.001)]


@pytest.mark.parametrize(("z_c_m", "dt_s"), CASES)
def test_discretization_equals_matrix_exponential(z_c_m: float, dt_s: float) -> None:
    """A, B equal the blocks of expm([[A_c, B_c], [0, 0]] dt) (exact ZOH, computed by scipy)."""
    model = discretize_cart_table(z_c_m, dt_s)
    A_c, B_c, _ = model.continuous()
    augmented = np.zeros((4, 4))
    augmented[:3, :3] = A_c
    augmented[:3, 3:] = B_c
    phi = scipy.linalg.expm(augmented * dt_s)
    np.testing.assert_allclose(model.A, phi[:3, :3], rtol=0, atol=EXACT_TOL)
    np.testing.assert_allclose(model.B, phi[:3, 3:], rtol=0, atol=EXACT_TOL)


def test_output_is_the_patent_zmp() -> None:
    """C = [1, 0, -z_c/g] with g = GRAVITY_M_S2 ([0101])."""
    model = CartTable(z_c_m=0.9, dt_s=0.005)
    np.testing.assert_array_equal(model.C, [[1.0, 0.0, -0.9 / GRAVITY_M_S2]])
    assert model.omega_rad_s == pytest.approx(np.sqrt(GRAVITY_M_S2 / 0.9))


def test_simulation_equals_state_recursion() -> None:
    """simulate_cart_table's closed form equals s_{k+1} = A s_k + B v_k, ZMP = C s_k."""
    model = discretize_cart_table(1.0, 0.005)
    rng = np.random.default_rng(7)
    jerk = rng.normal(scale=5.0, size=(500, 2))
    s0 = rng.normal(scale=0.1, size=(3, 2))
    sim = simulate_cart_table(model, jerk, s0)
    state = s0.copy()
    for k in range(jerk.shape[0]):
        np.testing.assert_allclose(sim.com_m[k], state[0], atol=RECURSION_TOL)
        np.testing.assert_allclose(sim.com_vel_m_s[k], state[1], atol=RECURSION_TOL)
        np.testing.assert_allclose(sim.com_acc_m_s2[k], state[2], atol=RECURSION_TOL)
        np.testing.assert_allclose(sim.zmp_m[k], (model.C @ state)[0], atol=RECURSION_TOL)
        state = model.A @ state + model.B @ jerk[k][None, :]
    np.testing.assert_allclose(sim.final_state, state, atol=RECURSION_TOL)


def test_constant_acceleration_matches_physics() -> None:
    """No jerk from x'' = a: x = x0 + a t^2 / 2 and the ZMP sits z_c a / g behind the COG."""
    model = discretize_cart_table(1.0, 0.01)
    a = 0.3
    sim = simulate_cart_table(model, np.zeros((101, 1)), np.array([[0.02], [0.0], [a]]))
    t = np.arange(101) * 0.01
    np.testing.assert_allclose(sim.com_m[:, 0], 0.02 + a * t**2 / 2, atol=EXACT_TOL)
    np.testing.assert_allclose(sim.zmp_m[:, 0], sim.com_m[:, 0] - a / GRAVITY_M_S2, atol=EXACT_TOL)


def test_lifted_matrices_predict_the_simulation() -> None:
    """s_i = Phi[i] s_0 + Gamma[i] v reproduces the simulated states for every i."""
    model = discretize_cart_table(1.0, 0.005)
    rng = np.random.default_rng(3)
    jerk = rng.normal(size=(12, 1))
    s0 = rng.normal(size=(3, 1))
    sim = simulate_cart_table(model, jerk, s0)
    Phi, Gamma = lift_cart_table(model, 12)
    states = np.stack([sim.com_m[:, 0], sim.com_vel_m_s[:, 0], sim.com_acc_m_s2[:, 0]], axis=1)
    for i in range(12):
        np.testing.assert_allclose(Phi[i] @ s0[:, 0] + Gamma[i] @ jerk[:, 0], states[i], atol=1e-12)
    np.testing.assert_allclose(Phi[12] @ s0[:, 0] + Gamma[12] @ jerk[:, 0], sim.final_state[:, 0])


def test_arrays_are_read_only() -> None:
    """The model and trajectory arrays cannot be changed in place."""
    model = discretize_cart_table(1.0, 0.005)
    sim = simulate_cart_table(model, np.zeros((3, 1)), np.zeros((3, 1)))
    for arr in (model.A, model.B, model.C, sim.com_m, sim.zmp_m):
        with pytest.raises(ValueError):
            arr[0, 0] = 1.0


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: discretize_cart_table(1.0, 0.0), "dt_s"),
        (lambda: discretize_cart_table(1.0, -0.005), "dt_s"),
        (lambda: discretize_cart_table(0.0, 0.005), "z_c_m"),
        (lambda: discretize_cart_table(float("nan"), 0.005), "z_c_m"),
        (lambda: discretize_cart_table("tall", 0.005), "z_c_m"),
        (lambda: simulate_cart_table(CartTable(1.0, 0.005), np.zeros(5), np.zeros((3, 1))), "jerk"),
        (
            lambda: simulate_cart_table(CartTable(1.0, 0.005), np.zeros((5, 2)), np.zeros((3, 1))),
            "initial_state",
        ),
        (lambda: lift_cart_table(CartTable(1.0, 0.005), 0), "n_steps"),
    ],
)
def test_bad_arguments_are_named(call, match: str) -> None:
    """Bad arguments raise PatientError (a ValueError) naming the argument."""
    with pytest.raises(PatientError, match=match):
        call()
