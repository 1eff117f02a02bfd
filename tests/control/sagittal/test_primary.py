"""The primary-loop interface and its default admittance law; the inhibitor's hysteresis."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control import (
    AdmittanceDesign,
    ControllerRunner,
    DiscreteController,
    Inhibitor,
    InhibitorSettings,
    design_admittance_controller,
    pd_gains,
)
from exotraj.errors import DesignError
from exotraj.model import Robot, linearize

#: DC gains from a discretized exact model: round-off only.
DC_TOL = 1e-9


def test_admittance_offset_has_the_desired_static_compliance(robots: dict) -> None:
    """theta_o / y_o at DC is 1 / k_o per joint, decoupled ([0044])."""
    robot = robots["sagittal"]
    k, beta = np.array([500.0, 400.0, 300.0]), np.array([50.0, 40.0, 30.0])
    c = design_admittance_controller(robot, k, beta)
    n = robot.nq
    dc = c.C[n:] @ np.linalg.solve(np.eye(c.n_states) - c.A, c.B[:, :n]) + c.D[n:, :n]
    np.testing.assert_allclose(dc, np.diag(1.0 / k), atol=DC_TOL)
    assert c.spectral_radius() < 1.0
    assert c.input_names[0] == "ankle_pitch_emg_nm"
    assert c.output_names[-1] == "hip_pitch_offset_rad"


def test_runner_steps_the_state_space(robots: dict) -> None:
    robot = robots["sagittal"]
    c = design_admittance_controller(robot, np.full(3, 400.0), np.full(3, 40.0))
    runner = ControllerRunner(c)
    w = np.arange(9.0)
    runner.inputs[:] = w
    y0 = runner.step().copy()
    np.testing.assert_allclose(y0, c.D @ w)
    np.testing.assert_allclose(runner.state, c.B @ w)


def test_bad_controller_shapes_are_rejected() -> None:
    with pytest.raises(DesignError, match="DiscreteController.B"):
        DiscreteController(np.eye(2), np.zeros((3, 1)), np.zeros((1, 2)), np.zeros((1, 1)),
                           1e-3, ("u",), ("y",))
    with pytest.raises(DesignError, match="dt_s"):
        DiscreteController(np.eye(1), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)),
                           0.0, ("u",), ("y",))


def test_inhibitor_has_hysteresis() -> None:
    inh = Inhibitor(InhibitorSettings(), (-0.05, 0.25), 1e-3)
    assert inh.update(0.0) == (False, 0.0)
    assert not inh.update(-0.025)[0]        # one noisy sample does not trip it (low-pass)
    for _ in range(100):
        on, _ = inh.update(-0.025)          # held within 3 cm of the heel edge: on
    assert on
    for _ in range(1000):
        on, _ = inh.update(0.0)             # back 5 cm inside: not yet 6 cm -> stays on
    assert on
    for _ in range(200):
        on, _ = inh.update(0.05)            # 10 cm inside and held long enough: off
    assert not on


#: The smoothstep's steepest slope is 1.5 / ramp: the level's largest step per sample [-].
SMOOTHSTEP_SLOPE = 1.5


def test_inhibition_level_ramps_smoothly_both_ways() -> None:
    """The level never jumps: 0 -> 1 in ramp_s, steps bounded by 1.5 dt / ramp_s, and back."""
    settings = InhibitorSettings()
    dt = 1e-3
    inh = Inhibitor(settings, (-0.05, 0.25), dt)
    levels = [inh.update(-0.04)[1] for _ in range(1000)]
    levels += [inh.update(0.1)[1] for _ in range(1500)]
    steps = np.abs(np.diff([0.0, *levels]))
    assert np.max(steps) <= SMOOTHSTEP_SLOPE * dt / settings.ramp_s + 1e-12
    assert levels[999] == 1.0 and levels[-1] == 0.0
    ramp_samples = int(round(settings.ramp_s / dt))
    first_full = levels.index(1.0)
    assert ramp_samples - 1 <= first_full <= ramp_samples + 100  # + the low-pass delay


def test_runner_blends_the_nominal_and_inhibited_laws(robots: dict) -> None:
    robot = robots["sagittal"]
    soft = design_admittance_controller(robot, np.full(3, 150.0), np.full(3, 15.0))
    stiff = design_admittance_controller(robot, np.full(3, 450.0), np.full(3, 26.0))
    w = np.arange(1.0, 10.0)
    outputs = {}
    for level in (0.0, 0.5, 1.0):
        runner = ControllerRunner(soft, stiff)
        runner.set_inhibition(level)
        runner.inputs[:] = w
        runner.step()
        outputs[level] = runner.state.copy()
    np.testing.assert_allclose(outputs[0.0], soft.B @ w)
    np.testing.assert_allclose(outputs[1.0], stiff.B @ w)
    np.testing.assert_allclose(outputs[0.5], 0.5 * (soft.B + stiff.B) @ w)


#: The postures the sit-stand exercises pass through [deg] (ankle, knee, hip): standing, the
#: forward lean, the seated squat, and the chair_posture scenario's corrected chair posture
#: and lift-off (the postural loop holds the ankle near its +30 deg range end there).
SIT_STAND_POSTURES_DEG = [(0.0, 0.0, 0.0), (20.0, -60.0, 100.0), (25.0, -100.0, 120.0),
                          (28.0, -88.0, 91.0), (28.0, -60.0, 40.0)]
#: Worst damping ratio of the default PD's error poles over those postures: 0.63 measured
#: (seated squat, 8.9 rad/s); 0.6 leaves room for another patient, not for the 0.13 of a
#: PD designed standing only [-].
MIN_DAMPING_RATIO = 0.6
#: Slowest error pole then: 6.5 rad/s measured (a real one, standing); above the postural
#: loop's ~4 rad/s, which the small-gain test of ``exotraj.control.sagittal.posture`` needs (the
#: standing-only design's crouched 3.8 rad/s fails it) [rad/s].
MIN_ERROR_POLE_RAD_S = 6.0


#: The design postures ``exotraj.simulation`` uses for the sit-stand exercises: standing and
#: their most crouched keyframe, the seated squat [rad].
SIT_STAND_DESIGN = AdmittanceDesign(design_postures_rad=(
    (0.0, 0.0, 0.0), tuple(np.radians([25.0, -100.0, 120.0]))))


def _error_poles(robot: Robot, kp: np.ndarray, kd: np.ndarray,
                 posture_deg: tuple[float, ...]) -> np.ndarray:
    """Poles of M e'' + (K_d + D) e' + (K_p + dG/dtheta) e = 0 at the posture [rad/s]."""
    plant = linearize(robot, np.radians(posture_deg))
    n = robot.nq
    mass = plant.mass_matrix
    a = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(mass, kp + plant.gravity_stiffness),
                   -np.linalg.solve(mass, kd + plant.damping)]])
    return np.linalg.eigvals(a)


def test_an_explicit_design_posture_places_the_poles_exactly(robots: dict) -> None:
    """At ``design_posture_rad`` the linear error poles are omega = 12 rad/s, zeta = 0.9."""
    robot = robots["sagittal"]
    kp, kd = pd_gains(robot, AdmittanceDesign(design_posture_rad=(0.0, 0.0, 0.0)))
    poles = _error_poles(robot, kp, kd, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(np.abs(poles), 12.0, rtol=1e-9)
    np.testing.assert_allclose(-poles.real / np.abs(poles), 0.9, rtol=1e-9)


@pytest.mark.parametrize("posture_deg", SIT_STAND_POSTURES_DEG)
def test_default_pd_is_well_damped_in_every_sit_stand_posture(robots: dict,
                                                              posture_deg: tuple) -> None:
    """Designed over standing and the seated squat (averaged plants), the crouched "sink" mode
    (ankle : knee : hip ~ -0.45 : 1 : -0.7) stays fast and damped (module docstring of
    ``exotraj.control.sagittal.primary``)."""
    robot = robots["sagittal"]
    kp, kd = pd_gains(robot, SIT_STAND_DESIGN)
    poles = _error_poles(robot, kp, kd, posture_deg)
    assert np.min(-poles.real / np.abs(poles)) >= MIN_DAMPING_RATIO
    assert np.min(np.abs(poles)) >= MIN_ERROR_POLE_RAD_S


def test_a_pd_designed_standing_leaves_the_crouched_mode_lightly_damped(robots: dict) -> None:
    """Why the sit-stand design averages: designed standing only, the seated squat's sink mode is at
    3.8 rad/s with zeta 0.13, inside the postural loop's band."""
    robot = robots["sagittal"]
    kp, kd = pd_gains(robot, AdmittanceDesign())
    poles = _error_poles(robot, kp, kd, (25.0, -100.0, 120.0))
    slowest = poles[np.argmin(-poles.real / np.abs(poles))]
    assert -slowest.real / abs(slowest) < 0.2
    assert abs(slowest) < 5.0


def test_bad_design_postures_are_rejected() -> None:
    with pytest.raises(DesignError, match="design_postures_rad"):
        AdmittanceDesign(design_postures_rad=((0.0, 0.0, 0.0), (0.0, 0.0)))
