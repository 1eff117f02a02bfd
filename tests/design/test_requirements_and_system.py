"""DesignRequirements validation and the structure of the extended systems."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotraj.design import DesignRequirements, build_extended_system
from exotraj.errors import DesignError
from exotraj.model.linear_plant import case_study_plant


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"stiffness_nm_rad": [150.0, -1.0, 150.0], "viscosity_nms_rad": 30.0},
         "stiffness_nm_rad"),
        ({"stiffness_nm_rad": [150.0] * 3, "viscosity_nms_rad": [30.0, 30.0]},
         "viscosity_nms_rad"),
        ({"stiffness_nm_rad": [150.0] * 3, "viscosity_nms_rad": 30.0,
          "inertia_uncertainty": 1.5}, "inertia_uncertainty"),
        ({"stiffness_nm_rad": [150.0] * 3, "viscosity_nms_rad": 30.0,
          "reference_range_rad": -0.1}, "reference_range_rad"),
    ],
)
def test_bad_requirements_are_rejected(kwargs, match):
    with pytest.raises(DesignError, match=match):
        DesignRequirements(**kwargs)


def test_requirements_arrays_are_read_only():
    req = DesignRequirements.therapist_default()
    with pytest.raises(ValueError):
        req.stiffness_nm_rad[0] = 1.0


def test_weight_gain_sets_the_relative_tolerance():
    """h / lambda x (C_max / k_o) = 1 / tolerance, whatever the stiffness."""
    for k in (50.0, 300.0):
        req = DesignRequirements.therapist_default(stiffness_nm_rad=k)
        dc = req.weight_gain / req.weight_bandwidth_rad_s * req.patient_torque_nm / k
        np.testing.assert_allclose(dc, 1.0 / req.admittance_tolerance)


def test_patent_case_study_reading():
    req = DesignRequirements.patent_case_study()
    np.testing.assert_allclose(1.0 / req.stiffness_nm_rad, 20.0)  # "up to 20 rad/(N m)"
    assert req.weight_bandwidth_rad_s == 10.0  # omega_n


@pytest.mark.parametrize("form", ["admittance", "impedance"])
def test_extended_system_shapes_and_strict_properness(form):
    """P has D11 = 0 and D22 = 0; D12 full column rank, D21 full row rank."""
    es = build_extended_system(case_study_plant().to_joint_space(),
                               DesignRequirements.therapist_default(), form)
    a, b1, b2, c1, c2, d11, d12, d21, d22 = es.partition()
    assert (es.n_w, es.n_u, es.n_z, es.n_y) == (18, 3, 9, 9)
    assert a.shape[0] == (21 if form == "admittance" else 18)
    assert not d11.any() and not d22.any()
    assert np.linalg.matrix_rank(d12) == 3 and np.linalg.matrix_rank(d21) == 9
    assert es.group("z_e") == slice(0, 3) and es.group("theta_dot_meas") == slice(6, 9)


def test_open_loop_plant_is_embedded():
    """The mechanics + motor block of P equals JointSpacePlant.state_space()."""
    plant = case_study_plant().to_joint_space()
    es = build_extended_system(plant, DesignRequirements.therapist_default())
    ss = plant.state_space()
    np.testing.assert_allclose(es.A[:9, :9], ss.A)
    np.testing.assert_allclose(es.B[:9, es.n_w:], ss.B[:, :3])


def test_desired_admittance_is_viscoelastic():
    """theta_o / c_p in P equals diag(1 / (k_o + beta_o s)) at every frequency."""
    req = DesignRequirements.therapist_default()
    es = build_extended_system(case_study_plant().to_joint_space(), req)
    sl, ml = es.state_group("theta_o"), es.state_group("muscle")
    a = es.A[sl, sl]
    for w in (0.1, 3.0, 30.0):
        g = np.linalg.solve(1j * w * np.eye(3) - a, es.A[sl, ml])
        np.testing.assert_allclose(np.diag(g), req.desired_admittance(1j * w), rtol=1e-12)


def test_requirements_must_match_the_plant():
    with pytest.raises(DesignError, match="joints"):
        build_extended_system(case_study_plant().to_joint_space(),
                              DesignRequirements.therapist_default(n_joints=2))


#: Closed form vs the extended system's own response: double precision on a 21-state solve.
WEIGHT_RTOL = 1e-9


def test_actuator_weight_adds_the_motor_torque_rate(plant):
    """u -> z_u of P is W_u(s) = 1 / B + s / (R (T_m s + 1)) per joint (the command against
    the budget B plus the motor torque rate tau_m' = s / (T_m s + 1) u against R): B at DC,
    R T_m above the motor bandwidth; R = inf gives back 1 / B."""
    from exotraj.design.verify import frequency_response

    budget, rate = np.array([300.0, 400.0, 400.0]), np.array([1.1e4, 2e4, 5e3])
    req = DesignRequirements(stiffness_nm_rad=np.full(3, 150.0), viscosity_nms_rad=30.0,
                             torque_rate_budget_nm_s=rate)
    es = build_extended_system(plant, req)
    zu, u = es.group("z_u"), slice(es.n_w, es.n_w + es.n_u)
    omega = np.array([1e-3, 3.0, 37.0, 100.0, 1e4])
    resp = frequency_response(es.A, es.B[:, u], es.C[zu], es.D[zu, u], omega)
    t_m = plant.motor_time_constant_s
    for k, w in enumerate(omega):
        s = 1j * w
        expected = 1 / budget + s / (rate * (t_m * s + 1))
        np.testing.assert_allclose(resp[k], np.diag(expected), rtol=WEIGHT_RTOL, atol=1e-15)
    plain = build_extended_system(plant, dataclasses.replace(req, torque_rate_budget_nm_s=np.inf))
    np.testing.assert_allclose(plain.D[zu, u], np.diag(1 / budget), rtol=1e-15)
    assert not plain.C[zu].any()


def test_torque_rate_budget_moves_the_zmp_half_a_foot_plate_per_motor_lag(plant):
    """R T_m / (m g) is half the support region's length (0.30 m): 0.15 m of ZMP; the
    admittance form's requirements carry it, the impedance form's do not (RATE_BUDGET_FORMS)."""
    from exotraj.design.scalings import requirements_for, torque_rate_budget_nm_s
    from exotraj.model import Exoskeleton

    heel, toe = Exoskeleton().footplate.sagittal_support_m
    for mass_kg, t_m in ((75.0, 0.01), (50.0, 0.02)):
        shift = torque_rate_budget_nm_s(mass_kg, t_m) * t_m / (mass_kg * 9.81)
        assert shift == pytest.approx((toe - heel) / 2, rel=1e-12)
    adm = requirements_for(plant, 75.0, np.array([300.0, 400.0, 400.0]),
                           uncertainty_torque_nm=120.0)
    imp = requirements_for(plant, 75.0, np.array([300.0, 400.0, 400.0]), form="impedance",
                           uncertainty_torque_nm=120.0)
    expected = torque_rate_budget_nm_s(75.0, plant.motor_time_constant_s)
    np.testing.assert_allclose(adm.torque_rate_budget_nm_s, expected, rtol=1e-12)
    assert np.isinf(imp.torque_rate_budget_nm_s).all()


def test_bad_torque_rate_budget_is_rejected():
    with pytest.raises(DesignError, match="torque_rate_budget_nm_s"):
        DesignRequirements(stiffness_nm_rad=[150.0] * 3, viscosity_nms_rad=30.0,
                           torque_rate_budget_nm_s=[1e4, 0.0, 1e4])
