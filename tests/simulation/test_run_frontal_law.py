"""``exotraj.simulate`` with a user's ``Controller`` in the frontal plane: the same seam as the
sagittal one (``exotraj.control.frontal.external``), scored by the same check.

The user-written law is a plain joint PD about the plan plus the plan's torque as feedforward.
On ``weight_shift`` it must keep the equilibrium through the lift-off, the single stance and
the touchdown, with the centre of pressure inside the support; a law that commands nothing
must fall (the check can fail). The seam is checked against the loop's own record: the law is
told the contact state the loop was in, and the references it is given are the plan's samples.
"""

from __future__ import annotations

import numpy as np
import pytest

import exotraj
from exotraj.control.frontal.reference import FrontalReference
from tests.simulation.test_run import NoTorque

#: PD gains per frontal joint (stance ankle roll, stance hip roll, free hip roll, free hip
#: pitch, free knee) [N m/rad]: the stance ankle's above the single-stance body's gravity
#: stiffness m g l ~ 75 kg x 9.81 x 1 m ~ 740 N m/rad; the free leg's joints carry one leg.
KP_NM_RAD = (2000.0, 1500.0, 1500.0, 300.0, 300.0)
#: Damping: a tenth of the stiffness [N m s/rad] (a 0.1 s time constant of each joint error).
KD_NMS_RAD = tuple(0.1 * k for k in KP_NM_RAD)


class FrontalPD:
    """u = K_p (q_ref - q) + K_d (q'_ref - q') + tau_ff [N m]; it keeps what it was given."""

    def __init__(self) -> None:
        self.kp, self.kd = np.array(KP_NM_RAD), np.array(KD_NMS_RAD)
        self.times: list[float] = []
        self.contact: list[bool | None] = []
        self.reference: list[np.ndarray] = []

    def reset(self) -> None:
        self.times.clear()
        self.contact.clear()
        self.reference.clear()

    def step(self, measurement: exotraj.Measurement, reference: exotraj.Reference) -> np.ndarray:
        self.times.append(measurement.time_s)
        self.contact.append(measurement.double_stance)
        self.reference.append(reference.angle_rad)
        return (self.kp * (reference.angle_rad - measurement.angle_rad)
                + self.kd * (reference.velocity_rad_s - measurement.velocity_rad_s)
                + reference.feedforward_nm)


@pytest.fixture(scope="module")
def pd_run(weight_shift_plan: exotraj.Plan) -> tuple[FrontalPD, exotraj.Simulation]:
    law = FrontalPD()
    return law, exotraj.simulate(weight_shift_plan, controller=law, seed=0)


def test_user_pd_keeps_the_weight_shift_and_passes_the_check(pd_run) -> None:
    law, simulation = pd_run
    result = simulation.result
    assert simulation.plane == "frontal" and simulation.equilibrium_kept
    assert simulation.time_s[-1] == pytest.approx(simulation.plan.duration_s)
    single = result.single_stance
    assert single.any() and not single.all()  # it lifted the foot and set it down again
    cop = np.where(single, result.stance_zmp_m[:, 1], result.zmp_m[:, 1])
    inside = np.minimum(cop - result.support_y_m[:, 0], result.support_y_m[:, 1] - cop)
    assert simulation.zmp_margin_m == pytest.approx(inside.min()) and inside.min() > 0.0
    report = exotraj.check(simulation)
    assert report.plane == "frontal" and report.passed, report.failed


def test_the_law_is_told_the_loops_contact_and_the_plans_references(pd_run) -> None:
    """Call k + 1 of ``step`` is the command after sample k (call 0 primes the law at t = 0):
    its contact is the stance the loop logged at that sample, its reference the plan's."""
    law, simulation = pd_run
    result = simulation.result
    n = len(result.time_s) - 1  # no command after the last sample
    np.testing.assert_allclose(law.times[1:n + 1], result.time_s[:n], atol=1e-12)
    logged_double = np.array([s == "double" for s in result.stance[:n]])
    assert np.array_equal(np.array(law.contact[1:n + 1], dtype=bool), logged_double)
    plan_reference = FrontalReference(simulation.plan)
    for k in range(0, n, 997):  # every ~1 s, off the plan's sample grid
        np.testing.assert_allclose(law.reference[k + 1],
                                   plan_reference.sample("q", result.time_s[k]), atol=1e-12)


def test_no_torque_falls_and_fails_the_check(weight_shift_plan: exotraj.Plan) -> None:
    simulation = exotraj.simulate(weight_shift_plan, controller=NoTorque(), seed=0)
    assert not simulation.equilibrium_kept and simulation.lost_at_s is not None
    assert not exotraj.check(simulation).passed
