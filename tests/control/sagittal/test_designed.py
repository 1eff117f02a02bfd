"""The controller of ``exotraj design`` in the nonlinear closed loop (``--controller``).

Two designs, made once per module: ``standing``, written by the ``exotraj design`` command
itself (the plant linearized at the upright posture, the command's only one), and ``squat``,
the same pipeline on the plant linearized at the seated squat of ``sit_stand_cycle``, written
by the command's own file writer. Numbers measured when these tests were written (default
75 kg / 1.75 m patient, k_o 150 N m/rad, beta_o 30 N m s/rad on every joint):

- quiet_standing, standing design: ZMP -0.0051..+0.0144 m (default law -0.0029..+0.0116).
- sit_stand_cycle, standing design (with its inhibited pair): equilibrium LOST backward
  (4.644 s with the EMG ramp alone). The frozen linearization along the reference says why:
  the standing design's closed loop has a pole with real part > 0 from t ~ 2.1 s (q ~ [0.24,
  -0.73, 1.2] rad) on, +3.15 rad/s at 15.8 rad/s at the squat, where the mass matrix is
  0.36..22.5 x the design's (generalized eigenvalues), far outside the verified 0.7..1.3
  spread. A design at the squat is stable at every posture of the exercise and keeps the ZMP
  in -0.035..+0.123 m; so does the posture schedule (tests/control/test_scheduled.py).
- the inhibited pair ([0117]): ``exotraj design`` writes controller_inhibited.* (k_o x 3,
  beta_o x sqrt 3; DC admittance -1.93, -1.95, -1.50 dB from 1 / (3 k_o)). Patient ankle push
  -20 N m (bell 1 s at 2 s) in limits_of_equilibrium: the pair keeps the ZMP (min -0.0385 m,
  inhibitor on 7.5 % of the run); the same run without the inhibitor is lost backward at
  3.097 s (seeds 0-3). At -30 N m the pair is lost (2.728 s) where the EMG ramp alone keeps it
  (-0.045 m): the stiffening returns the ankle, which moves the ZMP back.
- static admittance, -10 N m knee step in quiet standing (postural loop on): knee deflection
  theta - theta_ref - delta / C_o = 4.647e-3 rad/(N m) against the design's DC admittance
  4.649e-3 in controller.json and 1 / k_o = 6.667e-3 (-3.1 dB); without the gravity-offset
  correction 4.445e-3; the default law 6.673e-3.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import scipy.signal

from exotraj.control.sagittal.designed import (
    adapt_design,
    desired_admittance_filter,
    load_designed_controller,
)
from exotraj.design.folder import ControllerFileError, read_design
from exotraj.errors import DesignError
from exotraj.model import Exoskeleton, linearize
from exotraj.protocol import find_exercise, load_protocol
from exotraj.reference.plan import patient_for
from exotraj.simulation.sagittal.patient_model import BellTorque
from exotraj.simulation.sagittal.scenarios import build_problem
from exotraj.simulation.sagittal.simulator import SimulationSettings, simulate
from tests import cache

#: The sagittal support region [m] ([0096]-[0099]).
SUPPORT_M = (-0.05, 0.25)
#: Sample of sit_stand_cycle's planned reference at the seated squat (t = 4.0 s).
SQUAT_SAMPLE = 4000
#: The knee push of the admittance test [N m] (flexing: a positive one hyperextends) and its
#: constant part: raised-cosine bells of BELL_S started every BELL_S / 2 sum to a constant
#: after the first half bell, a smooth step at STEP_S..STEP_S + BELL_S / 2.
KNEE_PUSH_NM, BELL_S, STEP_S = -10.0, 2.0, 2.0
#: Average the deflection from here on [s]: 4 s after the step is constant, 10 of the slowest
#: closed-loop time constants (~0.35 s) and of the postural loop's (~0.25 s).
SETTLED_S = 6.0
#: Measured vs the design's linear DC admittance: the EMG noise (10 % relative + 0.3 N m,
#: zero mean) averaged over 14 s, the postural loop's residual coupling and the nonlinear
#: gravity about the deflected knee (0.05 rad); measured 0.05 %.
ADMITTANCE_RTOL = 0.02
#: The default law's admittance filter is exactly 1 / k_o; its stiff PD leaves ~0.1 %.
DEFAULT_ADMITTANCE_RTOL = 0.01
#: The gravity-offset correction must matter by more than this (measured 4.4 %).
CORRECTION_EFFECT = 0.02


@pytest.fixture(scope="module")
def exo() -> Exoskeleton:
    return Exoskeleton()


def _problem(name: str, exo: Exoskeleton, **changes):
    protocol = load_protocol(find_exercise(name), exo)
    problem = build_problem(protocol, patient_for(protocol, None, None), "nominal", None, None, exo)
    return dataclasses.replace(problem, **changes)


@pytest.fixture(scope="module")
def standing(tmp_path_factory) -> Path:
    """The default design, written by ``exotraj design`` (its files, as a user gets them; once
    for the suite: tests/cache.py)."""
    out = tmp_path_factory.mktemp("design") / "standing"
    code, _ = cache.cli_folder(cache.SAGITTAL_DESIGN, out)
    assert code == 0
    return out


@pytest.fixture(scope="module")
def squat(tmp_path_factory) -> Path:
    """The same design on the plant linearized at the seated squat of sit_stand_cycle (written
    once for the suite: tests/cache.py)."""
    out = tmp_path_factory.mktemp("design") / "squat"
    cache.cached_folder(_write_squat_design, out)
    return out


def _write_squat_design(out: Path) -> None:
    from exotraj.design.extended_system import build_extended_system
    from exotraj.design.folder import summarize_design, write_controller
    from exotraj.design.pipeline import check_design, design_controller
    from exotraj.design.sagittal.responses import dc_admittance
    from exotraj.design.scalings import requirements_for

    exo = Exoskeleton()
    problem = _problem("sit_stand_cycle", exo)
    robot = problem.robot
    plant = linearize(robot, problem.reference.angle_rad[SQUAT_SAMPLE])
    req = requirements_for(plant, 75.0, robot.max_torque_nm, 150.0, 30.0, "admittance")
    system = build_extended_system(plant, req, "admittance")
    result, _ = design_controller(system, 12)
    assert not check_design(result)
    dc = dc_admittance(system, (result.A, result.B, result.C, result.D))
    out.mkdir()
    write_controller(out, system, result, summarize_design(system, result, dc, [], 0.0))


# --- the adapter --------------------------------------------------------------------------


@pytest.mark.acceptance
def test_adapter_negates_the_error_inputs_and_adds_the_desired_admittance(standing) -> None:
    """Stepped on random inputs, the adapted controller's u_m is the design's u on
    [y_o, theta - theta_ref, theta'] minus K theta_o, and its theta_o is the ZOH of
    y_o / (k_o + beta_o s)."""
    design = read_design(standing)
    c = load_designed_controller(standing)
    n, ns = design.n_joints, design.n_states
    assert c.input_names[:2] == ("ankle_pitch_emg_nm", "knee_pitch_emg_nm")
    assert c.output_names[-1] == "hip_pitch_offset_rad"
    assert c.n_states == ns + n and c.dt_s == 1e-3
    rng = np.random.default_rng(0)
    x, x_k, theta_o = np.zeros(c.n_states), np.zeros(ns), np.zeros(n)
    a_o, b_o = desired_admittance_filter(design.stiffness_nm_rad, design.viscosity_nms_rad, 1e-3)
    for _ in range(50):
        w = rng.normal(size=3 * n)  # [y_o, theta_ref - theta, theta'_ref - theta']
        w_design = np.concatenate([w[:n], -w[n:]])
        y = c.C @ x + c.D @ w
        u = design.C_d @ x_k + design.D_d @ w_design
        np.testing.assert_allclose(
            y[:n], u - design.gravity_stiffness_nm_rad @ theta_o, rtol=1e-9, atol=1e-6
        )
        np.testing.assert_allclose(y[n:], theta_o, rtol=1e-12, atol=1e-15)
        x = c.A @ x + c.B @ w
        x_k = design.A_d @ x_k + design.B_d @ w_design
        theta_o = a_o * theta_o + b_o * w[:n]


@pytest.mark.acceptance
def test_offset_filter_is_the_zoh_of_the_desired_admittance() -> None:
    """(a, b) equal scipy's zero-order hold of 1 / (k_o + beta_o s); DC gain 1 / k_o."""
    k, beta = np.array([150.0, 400.0]), np.array([30.0, 4.0])
    a, b = desired_admittance_filter(k, beta, 1e-3)
    for j in range(2):
        ad, bd, *_ = scipy.signal.cont2discrete(
            tuple(np.array([[v]]) for v in (-k[j] / beta[j], 1 / beta[j], 1.0, 0.0)),
            1e-3,
            method="zoh",
        )
        np.testing.assert_allclose([a[j], b[j]], [ad[0, 0], bd[0, 0]], rtol=1e-12)
    np.testing.assert_allclose(b / (1 - a), 1 / k, rtol=1e-12)


@pytest.mark.acceptance
def test_without_correction_u_is_the_design_output(standing) -> None:
    design = read_design(standing)
    c = adapt_design(design, feedforward_offset_correction=False)
    np.testing.assert_array_equal(c.C[: design.n_joints, design.n_states :], 0.0)


def _corrupt(src: Path, dst: Path, how: str) -> Path:
    shutil.copytree(src, dst)
    npz, doc = dst / "controller.npz", dst / "controller.json"
    data = dict(np.load(npz))
    meta = json.loads(doc.read_text())
    if how == "no json":
        doc.unlink()
    elif how == "no folder":
        return dst / "absent"
    elif how == "other file":
        return dst / "report.md"
    elif how == "sample time":
        data["sample_time_s"] = np.array(2e-3)
    elif how == "joints":
        meta["plant"]["joint_names"] = ["ankle_pitch", "knee_pitch", "hip_roll"]
    elif how == "shape":
        data["B_d"] = data["B_d"][:, :6]
    elif how == "names":
        data["input_names"] = data["input_names"][::-1]
    elif how == "mixed":
        meta["A_d"][0][0] += 1.0
    elif how == "stiffness":
        meta["requirements"]["stiffness_nm_rad"] = [150.0, -1.0, 150.0]
    elif how == "field":
        del data["plant_gravity_stiffness"]
    np.savez(npz, **data)
    if doc.exists():
        doc.write_text(json.dumps(meta))
    return dst


@pytest.mark.parametrize(
    ("how", "match"),
    [
        ("no folder", r"absent: path = 'missing': expected the --out folder"),
        ("no json", r"controller.json: file = 'missing'"),
        ("other file", r"file name = 'report.md': expected a design folder"),
        ("sample time", r"sample_time_s = 0.002: expected 0.001 s"),
        ("joints", r"plant.joint_names = .*hip_roll.*expected the simulated model's joints"),
        ("shape", r"B_d.shape = \(12, 6\): expected \(12, 9\)"),
        ("names", r"input_names = \['theta_dot_meas_2'.*expected \['y_o_0'"),
        ("mixed", r"controller.json: A_d = 'differs from controller.npz'"),
        (
            "stiffness",
            r"requirements.stiffness_nm_rad = \[150.0, -1.0, 150.0\]: expected 3 "
            r"finite values > 0",
        ),
        ("field", r"controller.npz: plant_gravity_stiffness = 'missing'"),
    ],
)
@pytest.mark.acceptance
def test_bad_controller_files_are_refused(standing, tmp_path, how, match) -> None:
    """Each problem names the file, the field, the value and what was expected."""
    path = _corrupt(standing, tmp_path / "design", how)
    with pytest.raises(ControllerFileError, match=match) as err:
        load_designed_controller(path)
    assert isinstance(err.value, DesignError) and isinstance(err.value, ValueError)


@pytest.mark.acceptance
def test_cli_refuses_a_missing_controller(tmp_path) -> None:
    assert (
        cache.main(
            ["simulate", "--exercise", "quiet_standing", "--controller", str(tmp_path / "nothing")]
        )
        == 2
    )


# --- the nonlinear closed loop --------------------------------------------------------------


def _zmp_in_support(result) -> None:
    assert result.lost_at_s is None, f"lost {result.lost_direction} at {result.lost_at_s} s"
    assert SUPPORT_M[0] < result.zmp_min_m and result.zmp_max_m < SUPPORT_M[1]


@pytest.mark.acceptance
def test_quiet_standing_keeps_the_zmp_with_the_designed_controller(standing, exo) -> None:
    result = simulate(
        _problem("quiet_standing", exo),
        SimulationSettings(),
        controller=load_designed_controller(standing),
    )
    _zmp_in_support(result)


@pytest.mark.acceptance
def test_standing_design_alone_loses_the_sit_stand_cycle_where_its_loop_is_unstable(
    standing, exo
) -> None:
    """Physics says the standing design alone cannot hold the seated squat: along the
    reference its frozen-linearization loop turns unstable (the standing design's mass matrix
    is left far behind), and the nonlinear loop is lost backward after that, not before.
    (What holds the exercise: a design at the squat, below, or the posture schedule,
    tests/control/test_scheduled.py.)"""
    from exotraj.control.sagittal.inhibited_pair import load_designed_pair
    from exotraj.design.sagittal.coverage import loop_abscissa

    problem = _problem("sit_stand_cycle", exo)
    nominal, inhibited = load_designed_pair(standing)
    result = simulate(problem, SimulationSettings(), nominal, inhibited)
    assert result.lost_at_s is not None and result.lost_direction == "backward"
    doc = json.loads((standing / "controller.json").read_text())
    controller = tuple(np.array(doc[k]) for k in ("A", "B", "C", "D"))
    ref = problem.reference
    unstable = [
        ref.time_s[i]
        for i in range(0, ref.n_samples, 20)
        if loop_abscissa(linearize(problem.robot, ref.angle_rad[i]), controller) > 0
    ]
    assert unstable, "the standing design was expected to lose the squat"
    assert unstable[0] < result.lost_at_s  # measured 2.1 s then 4.6 s


def _max_real_pole(design_dir: Path, robot, posture: np.ndarray) -> float:
    from exotraj.design.extended_system import build_extended_system
    from exotraj.design.requirements import DesignRequirements
    from exotraj.design.verify import close_loop

    doc = json.loads((design_dir / "controller.json").read_text())
    req = DesignRequirements(**doc["requirements"])
    system = build_extended_system(linearize(robot, posture), req, "admittance")
    mats = [np.array(doc[k]) for k in ("A", "B", "C", "D")]
    return float(np.max(np.linalg.eigvals(close_loop(system, *mats)[0]).real))


@pytest.mark.acceptance
def test_why_the_standing_design_fails_the_squat(standing, squat, exo) -> None:
    """Frozen linearization: the standing design is unstable at the squat, the squat design is
    stable at the squat and standing; the squat's inertia leaves the verified 0.7..1.3."""
    problem = _problem("sit_stand_cycle", exo)
    robot, q_squat = problem.robot, problem.reference.angle_rad[SQUAT_SAMPLE]
    assert _max_real_pole(standing, robot, q_squat) > 1.0  # measured +3.15 rad/s
    assert _max_real_pole(squat, robot, q_squat) < 0.0
    assert _max_real_pole(squat, robot, np.zeros(3)) < 0.0
    import scipy.linalg

    ratio = scipy.linalg.eigvalsh(
        linearize(robot, q_squat).mass_matrix, linearize(robot).mass_matrix
    )
    assert ratio.min() < 0.7 and ratio.max() > 1.3  # measured 0.36 and 22.5


@pytest.mark.acceptance
def test_cli_sit_stand_cycle_keeps_the_zmp_with_the_squat_design(squat, tmp_path) -> None:
    out = tmp_path / "run"
    code = cache.main(
        ["simulate", "--exercise", "sit_stand_cycle", "--controller", str(squat), "--out", str(out)]
    )
    meta = json.loads((out / "metadata.json").read_text())
    assert code == 0, meta["checks"]
    assert meta["controller"]["primary"].startswith("designed H-infinity controller")
    assert meta["controller"]["design"]["protocol_compliance_replaced"]


def _knee_admittance(problem, controller) -> tuple[float, object]:
    pushes = tuple(
        BellTorque("knee_pitch", KNEE_PUSH_NM, STEP_S + i * BELL_S / 2, BELL_S)
        for i in range(int(2 * problem.reference.time_s[-1] / BELL_S) + 1)
    )
    result = simulate(
        dataclasses.replace(problem, patient_pushes=pushes),
        SimulationSettings(),
        controller=controller,
    )
    _zmp_in_support(result)
    settled = result.time_s >= SETTLED_S
    deflection = (result.angle_rad - result.reference_angle_rad - result.delta_rad)[settled, 1]
    torque = result.patient_torque_nm[settled, 1]
    np.testing.assert_allclose(torque, KNEE_PUSH_NM, rtol=1e-6)  # a constant step
    return float(deflection.mean() / KNEE_PUSH_NM), result


@pytest.mark.acceptance
def test_static_knee_admittance_is_the_designs(standing, exo) -> None:
    """A constant knee torque in quiet standing deflects the knee by the design's DC
    admittance (controller.json), ~-3 dB from 1 / k_o; the default law gives 1 / k_o."""
    design = read_design(standing)
    problem = _problem(
        "quiet_standing",
        exo,
        stiffness_nm_rad=design.stiffness_nm_rad,
        viscosity_nms_rad=design.viscosity_nms_rad,
    )
    designed, _ = _knee_admittance(problem, load_designed_controller(standing))
    np.testing.assert_allclose(designed, design.dc_admittance_rad_per_nm[1], rtol=ADMITTANCE_RTOL)
    desired = 1.0 / design.stiffness_nm_rad[1]
    assert 20 * np.log10(designed / desired) > -3.5  # the design's own tolerance (~3 dB)
    default, _ = _knee_admittance(problem, None)
    np.testing.assert_allclose(default, desired, rtol=DEFAULT_ADMITTANCE_RTOL)
    raw, _ = _knee_admittance(
        problem, load_designed_controller(standing, feedforward_offset_correction=False)
    )
    assert abs(raw / designed - 1) > CORRECTION_EFFECT  # the feedforward's K theta_o counts


# --- the inhibited design ([0117]) -----------------------------------------------------------

#: The inhibited design's DC admittance must be 1 / (factor k_o) within this (the brief).
INHIBITED_DC_TOLERANCE_DB = 3.0
#: The patient's ankle push that brings the ZMP to the inhibitor's threshold in the lean of
#: limits_of_equilibrium [N m] (a backward push: the ZMP goes toward the heel) and its bell.
ANKLE_PUSH_NM, ANKLE_PUSH_START_S, ANKLE_PUSH_S = -20.0, 2.0, 1.0


@pytest.mark.acceptance
def test_design_writes_the_inhibited_design_beside_the_nominal(standing) -> None:
    from exotraj.design.folder import read_inhibited_design

    nominal = read_design(standing)
    stiff = read_inhibited_design(standing, nominal)
    doc = json.loads((standing / "controller_inhibited.json").read_text())
    factor = doc["inhibited"]["stiffness_factor"]
    assert factor == 3.0 and not doc["verification_problems"]
    np.testing.assert_allclose(stiff.stiffness_nm_rad, factor * nominal.stiffness_nm_rad)
    np.testing.assert_allclose(stiff.viscosity_nms_rad, np.sqrt(factor) * nominal.viscosity_nms_rad)
    error_db = 20 * np.log10(stiff.dc_admittance_rad_per_nm * stiff.stiffness_nm_rad)
    assert np.all(np.abs(error_db) < INHIBITED_DC_TOLERANCE_DB), error_db
    summary = json.loads((standing / "controller.json").read_text())
    assert summary["inhibited_design"]["files"] == [
        "controller_inhibited.npz",
        "controller_inhibited.json",
    ]
    assert "## Inhibited design ([0117])" in (standing / "report.md").read_text()


@pytest.mark.acceptance
def test_parallel_pair_blends_the_outputs_of_both_designs(standing) -> None:
    """ControllerRunner on the pair at level s gives (1 - s) y_0 + s y_1 of the two designs,
    each stepped alone on the same inputs: both states run whatever s is."""
    from exotraj.control import ControllerRunner
    from exotraj.control.sagittal.inhibited_pair import load_designed_pair
    from exotraj.design.folder import read_inhibited_design

    nominal, inhibited = load_designed_pair(standing)
    alone = (
        adapt_design(read_design(standing)),
        adapt_design(read_inhibited_design(standing, read_design(standing))),
    )
    runner = ControllerRunner(nominal, inhibited)
    runner.reset()
    rng = np.random.default_rng(3)
    states = [np.zeros(c.n_states) for c in alone]
    for k in range(300):
        s = 0.5 - 0.5 * np.cos(np.pi * k / 299)  # a smooth ramp 0 -> 1
        runner.set_inhibition(s)
        w = rng.normal(size=9)
        runner.inputs[:] = w
        y = runner.step().copy()
        ys = []
        for i, c in enumerate(alone):
            ys.append(c.C @ states[i] + c.D @ w)
            states[i] = c.A @ states[i] + c.B @ w
        np.testing.assert_allclose(y, (1 - s) * ys[0] + s * ys[1], atol=1e-9)


@pytest.mark.parametrize(
    ("how", "match"),
    [
        ("flag", r"controller_inhibited.json: inhibited = None: expected \{'stiffness_factor'"),
        ("softer", r"requirements.stiffness_nm_rad = \[100.0, 450.0, 450.0\]: expected stiffer"),
    ],
)
@pytest.mark.acceptance
def test_bad_inhibited_designs_are_refused(standing, tmp_path, how, match) -> None:
    from exotraj.control.sagittal.inhibited_pair import load_designed_pair

    dst = tmp_path / "pair"
    shutil.copytree(standing, dst)
    doc_path = dst / "controller_inhibited.json"
    doc = json.loads(doc_path.read_text())
    if how == "flag":
        del doc["inhibited"]
    else:
        doc["requirements"]["stiffness_nm_rad"][0] = 100.0
    doc_path.write_text(json.dumps(doc))
    with pytest.raises(ControllerFileError, match=match):
        load_designed_pair(dst)


@pytest.mark.acceptance
def test_inhibitor_fires_with_the_designed_pair_and_keeps_the_zmp(standing, exo) -> None:
    """A patient ankle push during the forward lean of limits_of_equilibrium brings the ZMP to
    the inhibitor's threshold: with the designed pair blended by the inhibitor's level the ZMP
    is kept; the same run without the inhibitor is lost backward."""
    from exotraj.control.sagittal.inhibited_pair import load_designed_pair

    design = read_design(standing)
    problem = _problem(
        "limits_of_equilibrium",
        exo,
        stiffness_nm_rad=design.stiffness_nm_rad,
        viscosity_nms_rad=design.viscosity_nms_rad,
        patient_pushes=(
            BellTorque("ankle_pitch", ANKLE_PUSH_NM, ANKLE_PUSH_START_S, ANKLE_PUSH_S),
        ),
    )
    nominal, inhibited = load_designed_pair(standing)
    assert inhibited is not None
    kept = simulate(problem, SimulationSettings(), nominal, inhibited)
    _zmp_in_support(kept)
    assert kept.inhibitor_on.any()
    lost = simulate(problem, SimulationSettings(inhibitor=False), nominal, inhibited)
    assert lost.lost_at_s is not None and lost.lost_direction == "backward"
