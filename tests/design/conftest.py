"""Shared plants for the design tests: the patent's case study and a realistic synthetic one."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.model.linear_plant import JointSpacePlant, case_study_plant


def synthetic_plant() -> JointSpacePlant:
    """A 75 kg patient + 18 kg device, standing: the size the Pinocchio linearization gives.

    Mass matrix of order [[60, 25, 5], ...] kg m^2; gravity stiffness eigenvalues -750, -160,
    -55 N m/rad; damping 5 N m s/rad per joint; motor lag 10 ms.
    """
    mass = np.array([[60.0, 25.0, 5.0], [25.0, 20.0, 4.0], [5.0, 4.0, 3.0]])
    gravity = -np.array([[600.0, 250.0, 60.0], [250.0, 300.0, 60.0], [60.0, 60.0, 70.0]])
    return JointSpacePlant(("ankle_pitch", "knee_pitch", "hip_pitch"), np.zeros(3), mass,
                           5.0 * np.eye(3), gravity, 0.01)


@pytest.fixture(scope="module", params=["case_study", "synthetic"])
def plant(request) -> JointSpacePlant:
    if request.param == "case_study":
        return case_study_plant().to_joint_space()
    return synthetic_plant()
