"""The single-stance LQR schedule is computed once per process for the same model, postures and
actuated joints: a second run of the same plan gets the very designs (equal, bit for bit, to a
fresh computation), another patient or another actuated set gets its own, and the shared
designs are read-only so that no run can change another's."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control.frontal import lqr
from exotraj.control.frontal.reference import FrontalReference
from exotraj.model import Exoskeleton, Patient
from exotraj.model.frontal.dynamics import build_frontal_dynamics


def _dyn(patient: Patient):
    return build_frontal_dynamics(patient, Exoskeleton(), "right", "free")


def test_the_schedule_of_a_plan_is_computed_once_and_equals_a_fresh_one(weight_shift_plan):
    lqr._SCHEDULES.clear()
    first = lqr.schedule_single_stance(_dyn(weight_shift_plan.patient),
                                       FrontalReference(weight_shift_plan))
    again = lqr.schedule_single_stance(_dyn(weight_shift_plan.patient),
                                       FrontalReference(weight_shift_plan))
    assert len(lqr._SCHEDULES) == 1 and all(a[1] is b[1] for a, b in zip(first, again, strict=True))
    lqr._SCHEDULES.clear()
    fresh = lqr.schedule_single_stance(_dyn(weight_shift_plan.patient),
                                       FrontalReference(weight_shift_plan))
    assert [t for t, _ in fresh] == [t for t, _ in first]
    for (_, a), (_, b) in zip(first, fresh, strict=True):
        for name in a.__slots__:
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
    with pytest.raises(ValueError, match="read-only"):
        first[0][1].gain[0, 0] = 0.0


def test_another_patient_or_actuated_set_has_its_own_key(weight_shift_plan):
    times, postures = np.array([1.0]), np.zeros((1, 5))
    default = lqr._schedule_key(_dyn(weight_shift_plan.patient), times, postures, None)
    assert lqr._schedule_key(_dyn(Patient(1.6, 60.0)), times, postures, None) != default
    assert lqr._schedule_key(_dyn(weight_shift_plan.patient), times, postures,
                             np.arange(5)) != default
    assert lqr._schedule_key(_dyn(weight_shift_plan.patient), times, postures + 1e-9,
                             None) != default
    assert lqr._schedule_key(_dyn(weight_shift_plan.patient), times, postures,
                             None) == default
