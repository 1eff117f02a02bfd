"""``exotraj.design_controller``: one call for both planes, taking the plan.

A sagittal plan gives the same law as the patient with the protocol's compliance (the matrices
equal: the same deterministic pipeline); a frontal plan gives a ``FrontalDesign`` that is what
a design folder of ``exotraj design --plane frontal`` reads back as (it is written and read
through the one reader), for the protocol's hip compliance, whose 1 kHz law has the continuous
law's DC gain, and which ``exotraj.simulate`` runs on the plan with the equilibrium kept (an
acceptance test: the designed frontal loop takes about 40 s here).
"""

from __future__ import annotations

import numpy as np
import pytest

import exotraj
from exotraj.control.design_law import FRONTAL_HIP_JOINTS
from exotraj.errors import DesignError


@pytest.fixture(scope="module")
def frontal_design(weight_shift_plan: exotraj.Plan) -> exotraj.FrontalDesign:
    fractions: list[float] = []
    design = exotraj.design_controller(weight_shift_plan, with_nlp=False,
                                       progress=fractions.append)
    assert fractions == [0.0, 1.0]
    return design


@pytest.mark.acceptance
def test_a_sagittal_plan_designs_the_patients_law_for_its_compliance() -> None:
    protocol = exotraj.load_exercise("quiet_standing")
    plan = exotraj.plan_protocol(protocol, exotraj.Patient())
    from_plan = exotraj.design_controller(plan, with_nlp=False, inhibited=False)
    from_patient = exotraj.design_controller(
        exotraj.Patient(), stiffness_nm_rad=protocol.stiffness_nm_rad,
        viscosity_nms_rad=protocol.viscosity_nms_rad, with_nlp=False, inhibited=False)
    assert isinstance(from_plan, exotraj.PrimaryDesign) and from_plan.inhibited is None
    for name in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(from_plan.nominal, name),
                                      getattr(from_patient.nominal, name))


def test_a_frontal_plan_designs_the_hips_law_for_its_compliance(
        frontal_design: exotraj.FrontalDesign, weight_shift_plan: exotraj.Plan) -> None:
    protocol = weight_shift_plan.protocol
    hips = list(FRONTAL_HIP_JOINTS)
    assert isinstance(frontal_design, exotraj.FrontalDesign)
    assert frontal_design.source == "<in memory>"
    np.testing.assert_array_equal(frontal_design.stiffness_nm_rad,
                                  np.asarray(protocol.stiffness_nm_rad)[hips])
    np.testing.assert_array_equal(frontal_design.viscosity_nms_rad,
                                  np.asarray(protocol.viscosity_nms_rad)[hips])
    assert frontal_design.joint_names == tuple(weight_shift_plan.joint_names[:3])
    assert np.isfinite(frontal_design.hinf_norm) and frontal_design.hinf_norm > 0.0
    # The 1 kHz law is the Tustin discretisation of the continuous one: same DC gain.
    dc_c = frontal_design.D - frontal_design.C @ np.linalg.solve(frontal_design.A,
                                                                 frontal_design.B)
    n = frontal_design.A_d.shape[0]
    dc_d = frontal_design.D_d + frontal_design.C_d @ np.linalg.solve(
        np.eye(n) - frontal_design.A_d, frontal_design.B_d)
    np.testing.assert_allclose(dc_d, dc_c, rtol=1e-9, atol=1e-12)


@pytest.mark.acceptance
def test_the_frontal_design_runs_on_its_plan(frontal_design: exotraj.FrontalDesign,
                                             weight_shift_plan: exotraj.Plan) -> None:
    simulation = exotraj.simulate(weight_shift_plan, controller=frontal_design, seed=0)
    assert simulation.equilibrium_kept
    assert exotraj.check(simulation).passed


def test_options_of_the_other_plane_or_a_wrong_subject_are_refused(
        weight_shift_plan: exotraj.Plan) -> None:
    with pytest.raises(DesignError, match="sagittal options"):
        exotraj.design_controller(weight_shift_plan, form="impedance")
    with pytest.raises(DesignError, match="expected a Plan"):
        exotraj.design_controller("weight_shift")  # type: ignore[arg-type]
