"""The frontal design in the nonlinear single-stance model: Pinocchio ``aba`` of the roll chain
(free hip pitch and knee locked at the posture), the passive ankle pushed, the hips driven by
the 1 kHz discrete controller through their velocity loop and motor lag.

The reference run is the same loop with the linear plant, integrated the same way (RK4, 0.25
ms), so their difference is the plant's nonlinearity alone.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from exotraj.design.frontal.pipeline import design_frontal, prepare_frontal
from exotraj.design.frontal.stance import frontal_robot
from tests import cache

#: Integration: RK4 substeps of the 1 ms control period.
SUBSTEPS = 4
CONTROL_PERIOD_S = 1e-3
#: The patent's bell-shaped push on the standing ankle (Fig. 14-16): peak [N m], centre and
#: width [s].
PUSH_PEAK_NM = 10.0
PUSH_CENTRE_S = 0.5
PUSH_WIDTH_S = 0.1
#: Small pushes [N m] (joint excursions ~0.08 and ~0.3 deg) and their run [s]: at the
#: smaller the runs agree within ``LINEAR_AGREEMENT`` of the peak (measured 0.42 %), and the
#: disagreement grows in proportion to the push (the second-order remainder of a correct
#: tangent model; a modelling error would not shrink with the push): the ratio of the relative
#: disagreements is 4 within ``REMAINDER_RTOL`` (measured 3.94).
SMALL_PUSHES_NM = (0.05, 0.2)
SMALL_RUN_S = 1.2
LINEAR_AGREEMENT = 0.01
REMAINDER_RTOL = 0.1
#: After the 10 N m push the posture is recovered within this [rad] at the end of the run [s].
RECOVERY_TOLERANCE_RAD = np.radians(0.2)
RUN_S = 4.0


class _Loop:
    """The closed loop of the reduced Pinocchio model (or its linearization) and the design."""

    def __init__(self, problem, result) -> None:
        robot = frontal_robot()
        plant = problem.plant
        locked = [robot.model.getJointId(n) for n in plant.held_joint_names]
        self.model = pin.buildReducedModel(robot.model, locked, problem.posture_rad)
        self.data = self.model.createData()
        self.q0 = np.array(plant.posture_rad)
        self.g0 = pin.computeGeneralizedGravity(self.model, self.data, self.q0)
        self.damping = np.diag(plant.damping)
        self.kv = problem.requirements.velocity_gain_nms_rad
        self.tm = plant.motor_time_constant_s
        self.minv = np.linalg.inv(plant.mass_matrix)
        self.stiffness = plant.gravity_stiffness
        self.ctrl = (result.A_d, result.B_d, result.C_d, result.D_d)

    def _rates(self, x, u, t, peak, linear):
        q, v, tm = x[:3], x[3:6], x[6:8]
        push = peak * np.exp(-(((t - PUSH_CENTRE_S) / PUSH_WIDTH_S) ** 2))
        if linear:
            tau = np.r_[push, tm]
            a = self.minv @ (tau - self.damping @ v - self.stiffness @ (q - self.q0))
        else:  # the reference's gravity torque at the hips, none at the passive ankle
            tau = np.r_[push, self.g0[1:] + tm]
            a = pin.aba(self.model, self.data, q, v, tau - self.damping @ v)
        return np.concatenate([v, a, (self.kv * (u - v[1:]) - tm) / self.tm])

    def run(self, peak: float, linear: bool, run_s: float = RUN_S) -> np.ndarray:
        """Joint-angle deviations [rad] at every control period, (n_samples, 3)."""
        a_d, b_d, c_d, d_d = self.ctrl
        x, xk = np.r_[self.q0, np.zeros(5)], np.zeros(a_d.shape[0])
        h = CONTROL_PERIOD_S / SUBSTEPS
        out = []
        for k in range(int(run_s / CONTROL_PERIOD_S)):
            y = np.concatenate([np.zeros(2), x[:3] - self.q0, x[3:6]])
            u, xk = c_d @ xk + d_d @ y, a_d @ xk + b_d @ y
            for s in range(SUBSTEPS):
                t = k * CONTROL_PERIOD_S + s * h
                k1 = self._rates(x, u, t, peak, linear)
                k2 = self._rates(x + h / 2 * k1, u, t + h / 2, peak, linear)
                k3 = self._rates(x + h / 2 * k2, u, t + h / 2, peak, linear)
                k4 = self._rates(x + h * k3, u, t + h, peak, linear)
                x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            out.append(x[:3] - self.q0)
        return np.array(out)


@pytest.fixture(scope="module")
def loop():
    problem = cache.run(prepare_frontal)  # shared with test_design.py: tests/cache.py
    _, best, _ = cache.run(design_frontal, problem)
    return _Loop(problem, best)


def test_small_push_response_matches_the_linear_design_model(loop):
    """The design model is the tangent of the nonlinear closed loop (module docstring)."""
    relative = []
    for push in SMALL_PUSHES_NM:
        nonlinear = loop.run(push, linear=False, run_s=SMALL_RUN_S)
        linear = loop.run(push, linear=True, run_s=SMALL_RUN_S)
        relative.append(np.abs(nonlinear - linear).max() / np.abs(linear).max())
    assert relative[0] <= LINEAR_AGREEMENT
    ratio = SMALL_PUSHES_NM[1] / SMALL_PUSHES_NM[0]
    assert relative[1] / relative[0] == pytest.approx(ratio, rel=REMAINDER_RTOL)


def test_the_patent_ankle_push_is_rejected_by_the_hips_alone(loop):
    """10 N m on the passive stance ankle (Fig. 14-16): the loop stays inside the joint ranges
    and returns to the posture."""
    robot = frontal_robot()
    angles = loop.run(PUSH_PEAK_NM, linear=False)
    absolute = angles + loop.q0
    assert np.all(absolute >= robot.lower_rad[:3]) and np.all(absolute <= robot.upper_rad[:3])
    assert np.abs(angles[-1]).max() <= RECOVERY_TOLERANCE_RAD
