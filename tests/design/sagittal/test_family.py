"""Re-designs for what therapists change (claim 20): the inhibited design of [0117], a stiffness
family, and a posture schedule with its measured coverage (``exotraj.design.sagittal.family``,
``exotraj.design.sagittal.coverage``).

Numbers measured when these tests were written (75 kg / 1.75 m patient, 12 states):

- standing, k_o 150, beta_o 30 on every joint: DC admittance -3.00, -3.13, -2.50 dB from
  1 / k_o; the inhibited design (k_o 450, beta_o 52): -1.93, -1.95, -1.50 dB from
  1 / (3 k_o), verified norm 0.88; about 1.5 s per design.
- sit_stand_cycle (k_o 500/400/400, beta_o 50/40/40): designs at knee -100, -60, 0 degrees in
  ~4 s; the standing design alone holds knee >= -42 degrees (47 % of the exercise), the two
  flexed ones all of it; the blend's frozen margin 2.45 rad/s (a controller pole of the squat
  design, unobservable in the blend there); Floquet exponent -2.50 1/s at 1x..100x the
  exercise's speed, +17 1/s at 300x.
"""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control.sagittal.scheduled import hat_weights as loop_hat_weights
from exotraj.design.extended_system import build_extended_system
from exotraj.design.sagittal.coverage import (
    blend_controllers,
    floquet_exponent,
    loop_abscissa,
    loop_matrix,
    measure_coverage,
)
from exotraj.design.sagittal.family import (
    DesignPoint,
    design_inhibited,
    design_point,
    design_posture_schedule,
    design_stiffness_family,
    distinct_postures,
    hat_weights,
    scheduling_joint,
)
from exotraj.design.verify import close_loop
from exotraj.errors import DesignError
from exotraj.model import Exoskeleton, Patient, build_urdf, linearize, robot_from_xml
from exotraj.protocol import find_exercise, load_protocol
from tests import cache

#: The design's own admittance tolerance at DC (``DesignRequirements.admittance_tolerance``
#: 0.3 weighted below lambda; measured worst -3.13 dB at the 150 N m/rad knee).
DESIGN_DC_TOLERANCE_DB = 3.5
#: The brief's bound for the inhibited design: 1 / (factor k_o) within 3 dB.
INHIBITED_DC_TOLERANCE_DB = 3.0
#: Static solve vs the frequency response at 1e-4 rad/s (``responses.DC_FREQUENCY_RAD_S``):
#: the slowest closed-loop pole is ~2 rad/s, so the response there is DC to ~1e-4.
DC_METHODS_RTOL = 1e-3
#: Eigenvalues of the physical loop found among the extended system's closed loop (the same
#: plant and controller; the extended one adds the weights, muscle and filter states).
EIG_ATOL = 1e-6


@pytest.fixture(scope="module")
def robot():
    return robot_from_xml(
        build_urdf("sagittal", Patient(1.75, 75.0), Exoskeleton()).xml, "sagittal"
    )


@pytest.fixture(scope="module")
def nominal(robot) -> DesignPoint:
    return cache.run(design_point, robot, 75.0, None, 150.0, 30.0)  # tests/cache.py


@pytest.fixture(scope="module")
def inhibited(robot, nominal) -> DesignPoint:
    return cache.run(design_inhibited, robot, 75.0, nominal)


def _static_admittance(point: DesignPoint) -> np.ndarray:
    """C_o -> theta at DC from a static solve of the physical loop (plant + controller, the
    EMG y_o = C_o at DC, the muscle settled: c_p = C_o): an independent method from
    ``responses.dc_admittance`` (frequency response of the extended system)."""
    plant, (_, b_k, _, d_k) = point.system.plant, point.controller
    n = plant.n_joints
    ss = plant.state_space()
    a = loop_matrix(plant, point.controller)
    b_in = np.vstack([ss.B[:, n:] + ss.B[:, :n] @ d_k[:, :n], b_k[:, :n]])
    theta = -np.linalg.solve(a, b_in)[:n]
    return np.diagonal(theta)


@pytest.mark.acceptance
def test_inhibited_design_is_verified_and_its_dc_admittance_is_one_over_factor_k(
    nominal, inhibited
) -> None:
    assert nominal.verified and inhibited.verified, (nominal.problems, inhibited.problems)
    np.testing.assert_allclose(inhibited.stiffness_nm_rad, 3.0 * nominal.stiffness_nm_rad)
    np.testing.assert_allclose(inhibited.viscosity_nms_rad, np.sqrt(3.0) * 30.0)
    for point in (nominal, inhibited):
        np.testing.assert_allclose(
            _static_admittance(point), point.dc_admittance_rad_per_nm, rtol=DC_METHODS_RTOL
        )
    error = 20 * np.log10(inhibited.dc_admittance_rad_per_nm * 3.0 * 150.0)
    assert np.all(np.abs(error) < INHIBITED_DC_TOLERANCE_DB), error
    # the patient feels a stiffer joint: less deflection per N m at every joint
    assert np.all(inhibited.dc_admittance_rad_per_nm < nominal.dc_admittance_rad_per_nm)


@pytest.mark.acceptance
def test_stiffness_family_follows_each_row_per_joint(robot) -> None:
    """A vectorial grid: each design's DC admittance follows its own k_o at every joint."""
    k = np.array([[150.0, 300.0, 600.0], [600.0, 150.0, 300.0]])
    family = cache.run(design_stiffness_family, robot, 75.0, k, k / 5.0)
    assert family.all_verified, [p.problems for p in family.points]
    for point, row in zip(family.points, k, strict=True):
        np.testing.assert_array_equal(point.stiffness_nm_rad, row)
        assert np.all(np.abs(point.dc_error_db) < DESIGN_DC_TOLERANCE_DB), point.dc_error_db
    assert family.total_time_s >= sum(p.design_time_s for p in family.points)


@pytest.mark.parametrize(
    ("k", "beta", "match"),
    [
        ([[150.0, 150.0]], [[30.0, 30.0]], r"shape \(1, 2\): expected \(n_designs,\) or"),
        ([150.0, -1.0], [30.0, 30.0], r"expected finite values > 0"),
        ([150.0, 300.0], [30.0], r"viscosity_grid_nms_rad: shape \(1, 3\)"),
    ],
)
def test_bad_grids_are_refused(robot, k, beta, match) -> None:
    with pytest.raises(DesignError, match=match):
        design_stiffness_family(robot, 75.0, k, beta)


def test_bad_compliance_and_factor_are_refused(robot, nominal) -> None:
    with pytest.raises(DesignError, match=r"stiffness_nm_rad = \[150.0, 0.0\]: expected one"):
        design_point(robot, 75.0, None, [150.0, 0.0], 30.0)
    with pytest.raises(DesignError, match=r"inhibited stiffness factor = 0.5: expected > 1"):
        design_inhibited(robot, 75.0, nominal, 0.5)


# --- the posture schedule -------------------------------------------------------------------


@pytest.mark.acceptance
def test_hat_weights_are_linear_interpolation() -> None:
    """Against np.interp of each node's indicator, and the loop's float implementation."""
    nodes = np.array([-1.7, -1.0, 0.0])
    for x in np.linspace(-2.0, 0.5, 251):
        w = hat_weights(nodes, x)
        expected = [np.interp(x, nodes, np.eye(3)[i]) for i in range(3)]
        np.testing.assert_allclose(w, expected, atol=1e-12)
        np.testing.assert_allclose(loop_hat_weights(list(nodes), float(x)), w, atol=1e-12)
        assert np.count_nonzero(w) <= 2 and abs(w.sum() - 1) < 1e-12


def test_distinct_postures_and_scheduling_joint() -> None:
    keys = np.radians(
        [
            [0, 0, 0],
            [0, 0, 0],
            [20, -60, 100],
            [25, -100, 120],
            [25, -100, 120.5],
            [20, -60, 100],
            [0, 0, 0],
        ]
    )
    postures = distinct_postures(keys)
    assert postures.shape == (3, 3)
    assert scheduling_joint(postures) == 1  # the knee: gaps 40 deg, the hip's smallest 20
    with pytest.raises(DesignError, match="2 or more distinct postures"):
        scheduling_joint(postures[:1])


@pytest.fixture(scope="module")
def sit_stand():
    exo = Exoskeleton()
    protocol = load_protocol(find_exercise("sit_stand_cycle"), exo)
    patient = Patient(1.75, 75.0)
    robot = robot_from_xml(build_urdf("sagittal", patient, exo).xml, "sagittal")
    schedule = cache.run(  # once for the suite: tests/cache.py
        design_posture_schedule,
        robot,
        75.0,
        protocol.keyframes_rad,
        protocol.stiffness_nm_rad,
        protocol.viscosity_nms_rad,
    )
    plan = cache.plan("sit_stand_cycle", patient)  # plan_protocol(protocol, patient, exo)
    coverage = cache.run(measure_coverage, schedule, robot, plan.time_s, plan.angle_rad)
    return robot, schedule, coverage


@pytest.mark.acceptance
def test_schedule_designs_are_verified(sit_stand) -> None:
    _, schedule, _ = sit_stand
    assert schedule.joint_name == "knee_pitch"
    np.testing.assert_allclose(np.degrees(schedule.node_rad), [-100.0, -60.0, 0.0])
    assert all(p.verified for p in schedule.points), [p.problems for p in schedule.points]


@pytest.mark.acceptance
def test_loop_poles_are_the_extended_systems(sit_stand) -> None:
    """The physical loop's poles are among those of the extended system's closed loop (the
    verification's loop) at a posture the design was not made for."""
    robot, schedule, _ = sit_stand
    point = schedule.points[-1]  # standing design
    plant = linearize(robot, np.radians([20.0, -60.0, 100.0]))
    extended = build_extended_system(plant, point.system.requirements, point.system.form)
    big = np.linalg.eigvals(close_loop(extended, *point.controller)[0])
    for pole in np.linalg.eigvals(loop_matrix(plant, point.controller)):
        assert np.min(np.abs(big - pole)) < EIG_ATOL * max(1.0, abs(pole))


@pytest.mark.acceptance
def test_coverage_of_the_sit_stand_cycle(sit_stand) -> None:
    """The standing design alone loses the flexed postures; the flexed designs hold the whole
    exercise; the union covers it and the blend that runs is stable at every posture."""
    robot, schedule, cov = sit_stand
    squat, standing = 0, len(schedule.points) - 1
    assert cov.stable_mask[standing, 0] and not cov.stable_mask[standing].all()
    assert cov.stable_mask[squat].all()
    low = min(lo for lo, _ in cov.stable_ranges_rad(standing))
    assert np.radians(-60.0) < low < 0.0  # the standing design holds only the upper postures
    assert cov.union_covers and cov.blend_stable and cov.slow_enough
    q_squat = np.radians([25.0, -100.0, 120.0])
    assert loop_abscissa(linearize(robot, q_squat), schedule.points[standing].controller) > 0


@pytest.mark.acceptance
def test_floquet_exponent_of_a_constant_system_is_its_abscissa(sit_stand) -> None:
    """For A held constant the monodromy is exp(A T): its exponent is max Re eig(A)."""
    robot, schedule, _ = sit_stand
    a = loop_matrix(
        linearize(robot),
        blend_controllers([p.controller for p in schedule.points], np.array([0.0, 0.3, 0.7])),
    )
    expected = float(np.max(np.linalg.eigvals(a).real))
    assert floquet_exponent([a] * 50, np.full(50, 0.02)) == pytest.approx(expected, rel=1e-6)


@pytest.mark.acceptance
def test_scheduling_too_fast_is_not_hidden(sit_stand) -> None:
    """The Floquet exponent is negative at the exercise's speed and turns positive when the
    same postures are passed through fast enough: the check can fail."""
    _, _, cov = sit_stand
    assert cov.exercise_floquet_exponent_per_s < 0
    assert np.any(cov.floquet_exponent_per_s > 0)
    assert 1.0 <= cov.max_stable_speedup < cov.speedups[-1]
