"""The posture-scheduled designs take the device's motor lag (``docs/device.md``).

A 0.02 s motor lag device: every scheduled design's plant carries it, and the extended
system's motor states relax at -1/T = -50 1/s (the motor block is driven by the command only,
so -1/T is an eigenvalue of the open-loop A, once per joint), where the default device's are
at -100 1/s.
"""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.design.sagittal.family import design_point, design_posture_schedule

LAG_S = 0.02


def _motor_eigenvalue_count(system, lag_s: float) -> int:
    eigenvalues = np.linalg.eigvals(system.A)
    return int(np.sum(np.isclose(eigenvalues, -1.0 / lag_s, rtol=1e-9, atol=1e-9)))


@pytest.mark.acceptance
def test_scheduled_designs_take_the_device_lag(robots: dict) -> None:
    robot = robots["sagittal"]
    postures = np.radians([[0.0, 0.0, 0.0], [10.0, -30.0, 30.0]])
    schedule = design_posture_schedule(robot, 75.0, postures, 150.0, 30.0, order=8,
                                       inhibited_factor=3.0, with_nlp=False,
                                       motor_time_constant_s=LAG_S)
    points = schedule.points + schedule.inhibited
    assert len(schedule.points) == 2 and len(schedule.inhibited) == 2
    for point in points:
        assert point.system.plant.motor_time_constant_s == LAG_S
        assert _motor_eigenvalue_count(point.system, LAG_S) == robot.nq
    default = design_point(robot, 75.0, postures[0], 150.0, 30.0, order=8, with_nlp=False)
    assert _motor_eigenvalue_count(default.system, 0.01) == robot.nq
