"""``exotraj design`` through a local argparse parser (the lead wires it into exotraj/cli.py)."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from exotraj.cli.common import EXIT_INVALID, EXIT_OK
from exotraj.cli.design import add_design_parser
from exotraj.plots.sagittal.design import FIGURE_FILES
from tests import cache

JSON_KEYS = (
    "gamma",
    "hinf_norm",
    "hinf_norm_discrete",
    "reference_gamma",
    "controller_order",
    "max_controller_pole_rad_s",
    "closed_loop_stable",
    "stable_over_inertia_spread",
    "dc_admittance_rad_per_nm",
    "solve_time_s",
)


def run(argv):
    parser = argparse.ArgumentParser(prog="exotraj")
    sub = parser.add_subparsers(dest="command", required=True)
    add_design_parser(sub)
    args = parser.parse_args(argv)
    return args.run(args)


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "d"
    return out


@pytest.fixture(scope="module")
def json_run(designed):
    """``exotraj design --plane sagittal --json``: the suite's one run of it (tests/cache.py)."""
    code, stdout = cache.cli_folder(cache.SAGITTAL_DESIGN, designed)
    return code, json.loads(stdout)


def test_design_writes_the_files_and_exits_0(json_run, designed):
    code, summary = json_run
    assert code == EXIT_OK
    for name in ("controller.npz", "controller.json", "report.md", *FIGURE_FILES):
        assert (designed / name).is_file(), name
    data = np.load(designed / "controller.npz")
    assert data["A_d"].shape == data["A"].shape == (summary["controller_order"],) * 2
    doc = json.loads((designed / "controller.json").read_text())
    assert doc["input_names"][0].startswith("y_o") and len(doc["output_names"]) == 3
    assert "requirements" in doc and "plant" in doc


def test_json_summary_has_the_issue_keys(json_run):
    _, summary = json_run
    for key in JSON_KEYS:
        assert key in summary, key
    assert summary["closed_loop_stable"] and summary["stable_over_inertia_spread"]
    assert summary["max_controller_pole_rad_s"] < 2 * np.pi * 100
    assert len(summary["dc_admittance_rad_per_nm"]) == 3


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (
            ["--stiffness-nm-rad", "100", "200"],
            "--stiffness-nm-rad 100 200: got 2 values, expected 1",
        ),
        (["--viscosity-nms-rad", "-3"], "--viscosity-nms-rad -3: expected values > 0"),
        (
            ["--plane", "frontal", "--form", "impedance"],
            "--form impedance with --plane frontal: only the admittance form",
        ),
        (
            ["--plane", "frontal", "--stiffness-nm-rad", "1", "2", "3"],
            "got 3 values, expected 1 (all joints) or 2 (one per joint)",
        ),
        (
            ["--plane", "frontal", "--schedule-exercise", "sit_stand_cycle"],
            "--schedule-exercise sit_stand_cycle with --plane frontal",
        ),
        (
            ["--plane", "frontal", "--posture-deg", "40", "0", "0"],
            "start posture: right_ankle_roll = 40.00 deg is outside its range",
        ),
        (["--plane", "frontal", "--no-nlp"], "--no-nlp with --plane frontal"),
        (["--order", "13"], "--order 13"),
        (["--mass-kg", "500"], "mass_kg"),
        (["--posture-deg", "25", "20", "120"], "knee_pitch = 20.00 deg is outside its range"),
    ],
)
@pytest.mark.acceptance
def test_bad_input_exits_2_with_a_message(argv, match, capsys, tmp_path):
    assert run(["design", "--out", str(tmp_path / "x"), *argv]) == EXIT_INVALID
    assert match in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.acceptance
def test_no_nlp_keeps_the_balanced_truncation_only(json_run, tmp_path, capsys):
    """--no-nlp: one design tried (the reduction of the full-order controller, its note names
    the full order), verified, and not better than the default run, which also ran the NLP
    and kept the smaller verified norm."""
    out = tmp_path / "bt"
    assert run(["design", "--no-nlp", "--no-inhibited-design", "--out", str(out)]) == EXIT_OK
    report = (out / "report.md").read_text()
    tried = report.split("## Designs tried")[1].strip().splitlines()
    assert len(tried) == 1 and "full order" in tried[0], tried
    assert "fixed-structure NLP" not in capsys.readouterr().err
    doc = json.loads((out / "controller.json").read_text())
    assert doc["reference_gamma"] == pytest.approx(json_run[1]["reference_gamma"], rel=1e-9)
    assert doc["hinf_norm"] >= json_run[1]["hinf_norm"]


@pytest.mark.acceptance
def test_design_at_the_seated_squat_linearizes_there(tmp_path):
    """--posture-deg linearizes the plant at that posture (the mass matrix of a squat differs
    from the standing one: the design is written for the posture it holds near)."""
    out = tmp_path / "squat"
    argv = ["design", "--posture-deg", "25", "-100", "120"]
    assert cache.cli_folder(argv, out)[0] == EXIT_OK  # run(argv + --out) once: tests/cache.py
    plant = json.loads((out / "controller.json").read_text())["plant"]
    np.testing.assert_allclose(plant["plant_posture_rad"], np.radians([25.0, -100.0, 120.0]))
    summary = json.loads((out / "controller.json").read_text())
    assert summary["closed_loop_stable"] and summary["stable_over_inertia_spread"]


FRONTAL_KEYS = (
    "dc_foot_admittance_m_per_nm",
    "desired_dc_foot_admittance_m_per_nm",
    "actuated_joint_names",
    "posture_deg",
    "controllability",
)


@pytest.fixture(scope="module")
def frontal_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("frontal") / "d"
    code, stdout = cache.cli_folder(cache.FRONTAL_DESIGN, out)  # once: tests/cache.py
    return code, json.loads(stdout), out


@pytest.mark.acceptance
def test_frontal_design_writes_the_files_with_the_same_keys(frontal_run):
    """--plane frontal: exit 0, the sagittal JSON keys (hip admittances) plus the foot's, the
    frontal Fig. 8-11, and a controller from y = [EMG of 2 hips, 3 angles, 3 rates] to the 2
    hip velocity commands."""
    from exotraj.plots.frontal.design import FRONTAL_FIGURE_FILES

    code, summary, out = frontal_run
    assert code == EXIT_OK
    for key in JSON_KEYS + FRONTAL_KEYS:
        assert key in summary, key
    for name in ("controller.npz", "controller.json", "report.md", *FRONTAL_FIGURE_FILES):
        assert (out / name).is_file(), name
    doc = json.loads((out / "controller.json").read_text())
    assert len(doc["input_names"]) == 8 and doc["input_names"][0].startswith("y_o")
    assert doc["output_names"] == ["u_0", "u_1"]
    data = np.load(out / "controller.npz")
    order = summary["controller_order"]
    assert data["A_d"].shape == (order, order) and data["B"].shape == (order, 8)
    assert data["plant_foot_jacobian_m_rad"].shape == (2, 3)
    assert summary["closed_loop_stable"] and summary["stable_over_inertia_spread"]
    assert summary["max_controller_pole_rad_s"] < 2 * np.pi * 100
    assert summary["hinf_norm"] <= 1.05 * summary["reference_gamma"]
    assert len(summary["dc_admittance_rad_per_nm"]) == 2
