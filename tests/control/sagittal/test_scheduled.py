"""The posture-scheduled designed controller (``exotraj.control.sagittal.scheduled``) and its
closed loop.

The schedule is written once per module by ``exotraj design --schedule-exercise
sit_stand_cycle --no-inhibited-design`` (the inhibited variants of this exercise's stiff
compliance, k_o 1500/1200/1200, failed the 1 kHz discrete-norm check before the torque-rate
budget of the extended system and the warm start's pole screen; with both, the command with
them exits 0: measured on sit_stand_cycle nominal 17.4 mm with them, 17.5 mm without).
Measured when written: ``exotraj check --exercise sit_stand_cycle --controller DIR`` passes,
ZMP -0.0365..+0.1240 m, margin 13.5 mm (the default law: see
tests/simulation/test_exercises.py); with the torque-rate budget 17.5 mm.
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from exotraj.control.sagittal.scheduled import (
    ScheduledController,
    ScheduledRunner,
    hat_weights,
    load_scheduled_controller,
)
from exotraj.design.folder import SCHEDULE_FILE, ControllerFileError, is_schedule_folder
from exotraj.errors import DesignError
from tests import cache

#: The sagittal support region [m] ([0096]-[0099]).
SUPPORT_M = (-0.05, 0.25)
#: Stepping the parallel runner vs each design stepped alone: the same products summed in
#: another order (double precision, outputs ~1e2 N m).
STEP_ATOL = 1e-9


@pytest.fixture(scope="module")
def schedule_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("schedule") / "sit_stand"
    argv = ["design", "--schedule-exercise", "sit_stand_cycle", "--no-inhibited-design"]
    code, _ = cache.cli_folder(argv, out)  # run once for the suite: tests/cache.py
    assert code == 0
    return out


@pytest.fixture(scope="module")
def scheduled(schedule_dir) -> ScheduledController:
    return load_scheduled_controller(schedule_dir)


@pytest.mark.acceptance
def test_design_writes_the_schedule_and_its_coverage(schedule_dir, scheduled) -> None:
    doc = json.loads((schedule_dir / SCHEDULE_FILE).read_text())
    assert is_schedule_folder(schedule_dir)
    assert doc["scheduling_joint"] == "knee_pitch" and len(doc["nodes"]) == 3
    cov = doc["coverage"]
    assert cov["union_covers"] and cov["blend_stable"] and cov["floquet_exponent_per_s"][0] < 0
    assert not doc["verification_problems"]
    np.testing.assert_allclose(np.degrees(scheduled.node_rad), [-100.0, -60.0, 0.0])
    # the designs carry the exercise's compliance, so none replaces the protocol's
    np.testing.assert_allclose(scheduled.designs[0].stiffness_nm_rad, [500.0, 400.0, 400.0])


def _step_alone(controller, x, w):
    y = controller.C @ x + controller.D @ w
    return controller.A @ x + controller.B @ w, y


@pytest.mark.acceptance
def test_runner_is_the_weighted_sum_of_the_designs_run_in_parallel(scheduled) -> None:
    """Stepped on random inputs with a moving scheduling angle, the runner's output is
    sum_i w_i y_i of the designs each stepped alone on the same inputs."""
    runner = scheduled.make_runner()
    runner.reset()
    rng = np.random.default_rng(1)
    states = [np.zeros(c.n_states) for c in scheduled.controllers]
    knee = np.linspace(-1.9, 0.2, 200)  # across every node and beyond both ends
    for angle in knee:
        w = rng.normal(size=len(scheduled.input_names))
        runner.schedule(np.array([0.1, angle, 0.5]))
        runner.inputs[:] = w
        y = runner.step().copy()
        weights = hat_weights(list(scheduled.node_rad), float(angle))
        expected = np.zeros_like(y)
        for i, c in enumerate(scheduled.controllers):
            states[i], y_i = _step_alone(c, states[i], w)
            expected += weights[i] * y_i
        np.testing.assert_allclose(y, expected, atol=STEP_ATOL)
        np.testing.assert_allclose(runner.weights, weights, atol=1e-15)


@pytest.mark.acceptance
def test_inhibition_blends_each_design_with_its_variant(scheduled) -> None:
    """y = sum_i w_i ((1 - s) y_i + s y_i'): variants here are the designs in reverse order
    (any designs with the same interface test the arithmetic)."""
    parts = scheduled.controllers
    both = ScheduledController(parts, parts[::-1], scheduled.node_rad, 1, (), "test")
    runner = ScheduledRunner(both)
    assert runner.has_inhibited
    rng = np.random.default_rng(2)
    states = [np.zeros(c.n_states) for c in parts + parts[::-1]]
    angle, s = -0.8, 0.37
    runner.schedule(np.array([0.0, angle, 0.0]))
    runner.set_inhibition(s)
    weights = hat_weights(list(scheduled.node_rad), angle)
    for _ in range(20):
        w = rng.normal(size=len(scheduled.input_names))
        runner.inputs[:] = w
        y = runner.step().copy()
        expected = 0.0
        for i, c in enumerate(parts + parts[::-1]):
            states[i], y_i = _step_alone(c, states[i], w)
            node = i % len(parts)
            expected = expected + weights[node] * ((1 - s) if i < len(parts) else s) * y_i
        np.testing.assert_allclose(y, expected, atol=STEP_ATOL)


@pytest.mark.acceptance
def test_fast_switching_is_recorded_not_hidden(scheduled) -> None:
    """A measured angle that jumps across the nodes moves the weights by 1 in one sample
    (nothing smooths it) and the runner reports that rate; a slow ramp reports its own."""
    runner = scheduled.make_runner()
    dt = scheduled.dt_s
    slope = 1.0 / np.min(np.diff(scheduled.node_rad))
    rate_rad_s = 0.5
    for k in range(400):  # -1.6 .. -1.4 rad: between the first two nodes (-100, -60 deg)
        runner.schedule(np.array([0.0, -1.6 + rate_rad_s * k * dt, 0.0]))
    gap = scheduled.node_rad[1] - scheduled.node_rad[0]
    assert runner.max_weight_rate_per_s == pytest.approx(rate_rad_s / gap, rel=1e-6)
    assert runner.max_weight_rate_per_s <= slope * rate_rad_s * (1 + 1e-9)
    runner.schedule(np.array([0.0, scheduled.node_rad[0], 0.0]))
    runner.schedule(np.array([0.0, scheduled.node_rad[-1], 0.0]))
    assert runner.max_weight_rate_per_s == pytest.approx(1.0 / dt)


@pytest.mark.acceptance
def test_check_passes_with_the_schedule(schedule_dir, capsys) -> None:
    code = cache.main(
        ["check", "--exercise", "sit_stand_cycle", "--controller", str(schedule_dir), "--json"]
    )
    summary = json.loads(capsys.readouterr().out)
    assert code == 0, summary
    (result,) = summary["results"]
    zmp = next(c for c in result["checks"] if c["name"] == "zmp_region")
    assert zmp["passed"] and zmp["value"] > 0  # the margin to the footplate [m]


@pytest.mark.acceptance
def test_check_ankle_push_keeps_the_zmp_with_the_schedule(schedule_dir, capsys) -> None:
    """`exotraj check --exercise sit_stand_cycle --scenario ankle_push --controller DIR` keeps
    the ZMP on the footplate (lost before stop 18 by every designed controller: -2.5 mm with
    this schedule; kept since the holds at rest and the reserve were merged)."""
    code = cache.main(
        [
            "check",
            "--exercise",
            "sit_stand_cycle",
            "--scenario",
            "ankle_push",
            "--controller",
            str(schedule_dir),
            "--json",
        ]
    )
    (result,) = json.loads(capsys.readouterr().out)["results"]
    assert result["equilibrium_kept"], f"lost {result['lost_direction']} at {result['lost_at_s']} s"
    assert code == 0 and result["zmp_margin_m"] > 0


@pytest.mark.acceptance
def test_simulate_records_the_schedule(schedule_dir, tmp_path) -> None:
    out = tmp_path / "run"
    with contextlib.redirect_stdout(io.StringIO()):
        code = cache.main(
            [
                "simulate",
                "--exercise",
                "sit_stand_cycle",
                "--controller",
                str(schedule_dir),
                "--out",
                str(out),
            ]
        )
    meta = json.loads((out / "metadata.json").read_text())
    assert code == 0, meta["checks"]
    assert meta["controller"]["primary"].startswith("posture schedule of 3 designs")
    schedule = meta["controller"]["design"]["schedule"]
    assert schedule["scheduling_joint"] == "knee_pitch"
    assert not meta["controller"]["design"]["protocol_compliance_replaced"]
    data = np.load(out / "simulation.npz")
    zmp = data["zmp_x_m"][:, 0]
    assert SUPPORT_M[0] < zmp.min() and zmp.max() < SUPPORT_M[1]


def _corrupt(src: Path, dst: Path, how: str) -> Path:
    shutil.copytree(src, dst)
    doc = json.loads((dst / SCHEDULE_FILE).read_text())
    if how == "joint":
        doc["scheduling_joint"] = "hip_roll"
    elif how == "folder":
        doc["nodes"][1]["folder"] = "../elsewhere"
    elif how == "order":
        doc["nodes"] = doc["nodes"][::-1]
    elif how == "missing":
        shutil.rmtree(dst / doc["nodes"][0]["folder"])
    elif how == "one node":
        doc["nodes"] = doc["nodes"][:1]
    (dst / SCHEDULE_FILE).write_text(json.dumps(doc))
    return dst


@pytest.mark.parametrize(
    ("how", "match"),
    [
        ("joint", r"scheduling_joint = 'hip_roll': expected one of the model's joints"),
        ("folder", r"nodes\[1\].folder = '../elsewhere': expected the name of a design folder"),
        ("order", r"the knee_pitch angle of each design\) = .*expected strictly increasing"),
        ("missing", r"posture_0: path = 'missing'"),
        ("one node", r"nodes = '1 node\(s\)': expected a list of 2 or more design nodes"),
    ],
)
@pytest.mark.acceptance
def test_bad_schedules_are_refused(schedule_dir, tmp_path, how, match) -> None:
    path = _corrupt(schedule_dir, tmp_path / "schedule", how)
    with pytest.raises(ControllerFileError, match=match):
        load_scheduled_controller(path)
    assert cache.main(["simulate", "--exercise", "sit_stand_cycle", "--controller", str(path)]) == 2


@pytest.mark.acceptance
def test_a_schedule_needs_two_increasing_nodes(scheduled) -> None:
    with pytest.raises(DesignError, match="expected 2 or more"):
        ScheduledController(scheduled.controllers[:1], (), scheduled.node_rad[:1], 1, (), "x")
    with pytest.raises(DesignError, match="strictly increasing"):
        ScheduledController(scheduled.controllers, (), scheduled.node_rad[::-1], 1, (), "x")


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["--schedule-exercise", "sit_stand_cycl"], 'did you mean "sit_stand_cycle"'),
        (["--schedule-exercise", "weight_shift"], "weight_shift: a frontal exercise; expected"),
        (
            ["--schedule-exercise", "sit_stand_cycle", "--posture-deg", "0", "0", "0"],
            "--posture-deg 0 0 0 with --schedule-exercise sit_stand_cycle",
        ),
        (["--inhibited-stiffness-factor", "0.5"], "--inhibited-stiffness-factor 0.5: expected"),
    ],
)
@pytest.mark.acceptance
def test_bad_design_options_exit_2(argv, match, capsys, tmp_path) -> None:
    assert cache.main(["design", "--out", str(tmp_path / "x"), *argv]) == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
