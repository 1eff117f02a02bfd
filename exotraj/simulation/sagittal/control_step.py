"""The sagittal loop's whole per-sample control computation as one call (``ControlStep``):
from the sample's sensor readings to the motor command, steps 3.-5. of
``exotraj.simulation.sagittal.simulator`` (the COG of the measured angles, the Kalman filter,
the posture schedule's weights, the inhibitor, the postural loop, the primary law with its
feedforward and saturation).

``python_control_step`` is the loop's own Python parts (``LoopParts``), the default;
``exotraj.simulation.sagittal.compiled_step`` puts the compiled C step in its place. Either
is handed a sample as

    control(k, row, emg, q, v, theta_m, zmp_m, seated)
        -> (x^ [m], x'^ [m/s], p^ [m], inhibitor on, delta [rad], theta_o [rad], COG x, z [m])

with ``row`` the sample's ``known_rows`` row (a list; the safe stop rewrites the rows ahead),
``emg`` the EMG y_o [N m] (a list), q, v the plant's true angles and rates (arrays; the
encoders' noise is the run's ``noise_q`` / ``noise_v``), ``theta_m`` the measured angles,
``zmp_m`` the force sensors' ZMP, ``seated`` whether the seat holds the patient. It returns
what the loop logs and the supervisor watches: the estimates, the inhibitor's state (False
while seated: frozen, not updated), the postural correction delta, the compliant offset
theta_o the postural loop used this sample (the primary law's previous output), the moving
bodies' COG of the measured angles; it leaves the saturated motor command in the
feedforward's output buffer (``parts.feedforward.output``), which the plant step reads.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
import pinocchio as pin

from exotraj.control.sagittal.scheduled import ScheduledRunner
from exotraj.simulation.sagittal.loop_parts import LoopParts, primary_step, row_columns
from exotraj.simulation.sagittal.problem import SimulationProblem, SimulationSettings

__all__ = [
    "ControlStep",
    "PythonControlStep",
    "WholeStep",
    "python_control_step",
    "whole_com_terms",
]

#: (k, row, emg, q, v, theta_m, zmp_m, seated) -> (x^, x'^, p^, inhibitor on, delta,
#: theta_o, COG x, COG z) (module docstring).
ControlStep = Callable[..., tuple[float, float, float, bool, list[float], list[float],
                                  float, float]]


class WholeStep(Protocol):
    """A control step for ``simulate(..., step=...)``: ``bind`` gives the run's
    ``ControlStep`` on its parts (reset to the reference's first sample)."""

    def bind(self, problem: SimulationProblem, settings: SimulationSettings,
             parts: LoopParts) -> ControlStep: ...


class PythonControlStep:
    """The loop's own Python parts as a ``WholeStep``: ``simulate(..., step=
    PythonControlStep())`` is ``simulate(...)``, bit for bit (a seam for wrappers)."""

    def bind(self, problem: SimulationProblem, settings: SimulationSettings,
             parts: LoopParts) -> ControlStep:
        return python_control_step(problem, settings, parts)


def whole_com_terms(problem: SimulationProblem) -> tuple[float, float, float]:
    """(moving mass share, fixed feet's x and z shares [m]) of the whole-body COG."""
    robot = problem.robot
    fixed = robot.fixed_mass_kg * np.asarray(robot.fixed_com_m) / robot.total_mass_kg
    return ((robot.total_mass_kg - robot.fixed_mass_kg) / robot.total_mass_kg, float(fixed[0]),
            float(fixed[2]))


def python_control_step(problem: SimulationProblem, settings: SimulationSettings,
                        parts: LoopParts) -> ControlStep:
    """The loop's own parts as a ``ControlStep`` (module docstring), every per-sample call
    bound to a local of the closure; the state (delta, delta', the inhibitor's level,
    theta_o) carried from sample to sample in the closure."""
    robot = problem.robot
    n = robot.nq
    i_q, i_v, i_meas, _, _ = row_columns(n)
    model, meas_data = robot.model, robot.model.createData()
    share, fixed_x, fixed_z = whole_com_terms(problem)
    use_posture, use_inhibitor = settings.posture_control, settings.inhibitor
    zeros = [0.0] * n
    delta, delta_rate, level, offset = zeros, zeros, 0.0, zeros
    estimate, posture_advance, inhibit, hold_posture = (
        parts.estimator.update, parts.posture.advance, parts.inhibitor.update,
        parts.posture.hold)
    schedule = parts.runner.schedule if isinstance(parts.runner, ScheduledRunner) else None
    primary = primary_step(problem, parts)
    center_of_mass = pin.centerOfMass

    def control(k, row, emg, q, v, theta_m, zmp_m, seated):
        nonlocal delta, delta_rate, level, offset
        com_x_m, _, com_z_m = center_of_mass(model, meas_data, theta_m).tolist()
        x_hat, xd_hat, _, p_hat = estimate(share * com_x_m + fixed_x, zmp_m,
                                           share * com_z_m + fixed_z)
        if schedule is not None:  # the posture schedule's weights from the measured angles
            schedule(theta_m)
        on = False
        if use_inhibitor and not seated:  # seated, the seat holds the patient
            on, level = inhibit(p_hat)
        if use_posture:  # seated, the seat holds the patient: no correction, restarted on x^
            delta, delta_rate = hold_posture(x_hat, zeros) if seated else posture_advance(
                row[0], row[1], row[2], x_hat, p_hat, row[i_q:i_v], row[i_v:i_meas], offset)
        used = offset
        offset = primary(k, row, emg, level, delta, delta_rate, q, v, theta_m, x_hat, p_hat)
        return x_hat, xd_hat, p_hat, on, delta, used, com_x_m, com_z_m

    return control
