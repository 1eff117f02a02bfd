"""The primary-loop interface and its default admittance law; the inhibitor's hysteresis."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control import (
    ControllerRunner,
    DiscreteController,
    Inhibitor,
    InhibitorSettings,
    design_admittance_controller,
)
from exotraj.errors import DesignError

#: DC gains from a discretized exact model: round-off only.
DC_TOL = 1e-9


def test_admittance_offset_has_the_desired_static_compliance(robots: dict) -> None:
    """theta_o / y_o at DC is 1 / k_o per joint, decoupled ([0044])."""
    robot = robots["sagittal"]
    k, beta = np.array([500.0, 400.0, 300.0]), np.array([50.0, 40.0, 30.0])
    c = design_admittance_controller(robot, k, beta)
    n = robot.nq
    dc = c.C[n:] @ np.linalg.solve(np.eye(c.n_states) - c.A, c.B[:, :n]) + c.D[n:, :n]
    np.testing.assert_allclose(dc, np.diag(1.0 / k), atol=DC_TOL)
    assert c.spectral_radius() < 1.0
    assert c.input_names[0] == "ankle_pitch_emg_nm"
    assert c.output_names[-1] == "hip_pitch_offset_rad"


def test_runner_steps_the_state_space(robots: dict) -> None:
    robot = robots["sagittal"]
    c = design_admittance_controller(robot, np.full(3, 400.0), np.full(3, 40.0))
    runner = ControllerRunner(c)
    w = np.arange(9.0)
    runner.inputs[:] = w
    y0 = runner.step().copy()
    np.testing.assert_allclose(y0, c.D @ w)
    np.testing.assert_allclose(runner.state, c.B @ w)


def test_bad_controller_shapes_are_rejected() -> None:
    with pytest.raises(DesignError, match="DiscreteController.B"):
        DiscreteController(np.eye(2), np.zeros((3, 1)), np.zeros((1, 2)), np.zeros((1, 1)),
                           1e-3, ("u",), ("y",))
    with pytest.raises(DesignError, match="dt_s"):
        DiscreteController(np.eye(1), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)),
                           0.0, ("u",), ("y",))


def test_inhibitor_has_hysteresis() -> None:
    inh = Inhibitor(InhibitorSettings(), (-0.05, 0.25), 1e-3)
    assert inh.update(0.0) == (False, 1.0)
    assert inh.update(-0.025)[0]            # within 3 cm of the heel edge: on
    for _ in range(1000):
        on, _ = inh.update(0.0)             # back 5 cm inside: not yet 6 cm -> stays on
    assert on
    for _ in range(10):
        on, _ = inh.update(0.05)            # 10 cm inside and held long enough: off
    assert not on
