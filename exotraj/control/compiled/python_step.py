"""The same control step as ``build_step_function``, made of the Python loop's own parts
(``CartTableEstimator``, ``Inhibitor``, ``PostureLoop``, ``ControllerRunner``,
``ReferenceFeedforward``) in the loop's order: the reference the compiled step is verified
against, on the same vectors (``exotraj.control.compiled.layout``)."""

from __future__ import annotations

import numpy as np

from exotraj.control.compiled.spec import StepSpec
from exotraj.control.sagittal.estimator import CartTableEstimator
from exotraj.control.sagittal.inhibitor import Inhibitor
from exotraj.control.sagittal.posture import PostureLoop
from exotraj.control.sagittal.primary import ControllerRunner, ReferenceFeedforward

__all__ = ["PythonStep"]


class PythonStep:
    """``reset(com_x_m)``, then ``step(m, r)`` -> (u, flags, diag) per sample (the compiled
    step's outputs but x_next; flags without the fault slot's range checks: always 0)."""

    def __init__(self, spec: StepSpec) -> None:
        self.spec = spec
        robot, dt = spec.robot, spec.dt_s
        self._estimator = CartTableEstimator(spec.estimator)
        self._inhibitor = Inhibitor(spec.inhibition, spec.support_m, dt)
        self._posture = PostureLoop(robot, spec.posture, spec.strategy, spec.support_m, dt,
                                    offset_feedforward=spec.offset_feedforward)
        self._runner = ControllerRunner(spec.nominal, spec.inhibited)
        self._feedforward = ReferenceFeedforward(robot)
        self._data = robot.model.createData()
        self._n = robot.nq
        self._limit = np.asarray(robot.max_torque_nm, dtype=float)
        self.reset(0.0)

    def reset(self, com_x_m: float) -> None:
        self._estimator.reset(com_x_m)
        self._posture.reset(com_x_m)
        self._inhibitor.reset()
        self._runner.reset()
        self._offset = [0.0] * self._n
        self._level = 0.0

    def _com(self, theta_m: np.ndarray) -> tuple[float, float]:
        """The whole-body COG (x, z) [m] of the measured angles, as the loop takes it."""
        import pinocchio as pin

        robot = self.spec.robot
        moving = pin.centerOfMass(robot.model, self._data, theta_m)
        share = (robot.total_mass_kg - robot.fixed_mass_kg) / robot.total_mass_kg
        fixed = robot.fixed_mass_kg * np.asarray(robot.fixed_com_m) / robot.total_mass_kg
        return (share * float(moving[0]) + float(fixed[0]),
                share * float(moving[2]) + float(fixed[2]))

    def step(self, m: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        spec, n = self.spec, self._n
        theta_m, velocity_m, emg = m[:n], m[n:2 * n], m[2 * n:3 * n]
        zmp_meas, seated = float(m[3 * n]), bool(m[3 * n + 1])
        com_x, com_z = self._com(theta_m)
        x_hat, xd_hat, xdd_hat, p_hat = self._estimator.update(com_x, zmp_meas, com_z)
        if spec.inhibitor and not seated:
            _, self._level = self._inhibitor.update(p_hat)
        zeros = [0.0] * n
        delta, rate = zeros, zeros
        if spec.posture_control:
            delta, rate = self._posture.hold(x_hat, zeros) if seated else self._posture.advance(
                float(r[0]), float(r[1]), float(r[2]), x_hat, p_hat, r[3:3 + n].tolist(),
                r[3 + n:3 + 2 * n].tolist(), self._offset)
        runner, level = self._runner, self._level
        if spec.inhibited is not None:
            runner.set_inhibition(level)
        else:
            emg = emg * (1.0 - level)
        runner.inputs[:n] = emg
        runner.inputs[n:2 * n] = r[3:3 + n] + np.array(delta) - theta_m
        runner.inputs[2 * n:] = r[3 + n:3 + 2 * n] + np.array(rate) - velocity_m
        y = runner.step().copy()
        y[:n] += r[3 + 5 * n:3 + 6 * n]
        u = self._feedforward.command(r[3 + 2 * n:3 + 3 * n], r[3 + 3 * n:3 + 4 * n],
                                      r[3 + 4 * n:3 + 5 * n], np.array(delta), y[:n],
                                      y[n:]).copy()
        self._offset = y[n:].tolist()
        saturated = np.abs(u) >= self._limit
        flags = np.concatenate([[float(self._inhibitor.on)], saturated.astype(float), [0.0]])
        diag = np.concatenate([[x_hat, xd_hat, xdd_hat, p_hat, level], delta, y[n:]])
        return u, flags, diag
