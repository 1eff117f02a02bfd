"""The watchers' shared low-pass against the continuous first-order step response."""

from __future__ import annotations

import math

import pytest

from exotraj.control.low_pass import LowPass


def test_step_response_is_the_first_order_lag_at_the_samples() -> None:
    # tau y' = x - y from y(0) = 0 under a unit step: y(t) = 1 - exp(-t / tau), exact at
    # the samples for the zero-order-hold discretisation
    tau, dt = 0.02, 1e-3
    f = LowPass(tau, dt, initial=0.0)
    for k in range(1, 101):
        y = f.update(1.0)
        assert y == pytest.approx(1.0 - math.exp(-k * dt / tau), rel=1e-12)


def test_without_initial_value_the_first_sample_passes_and_reset_restarts() -> None:
    f = LowPass(0.02, 1e-3)
    assert f.value is None
    assert f.update(0.05) == 0.05
    f.update(0.0)
    f.reset()
    assert f.value is None
    assert f.update(-0.03) == -0.03
