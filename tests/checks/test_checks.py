"""The checks of a run (ZMP region, joint ranges, motor torques) and the report's table and
JUnit XML, on small synthetic runs whose verdict is known by construction."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from exotraj.checks import (
    check_joint_limits,
    check_torque_limits,
    check_zmp_region,
    evaluate_run,
    format_table,
    write_junit,
)
from exotraj.simulation import SimulationResult

LOWER, UPPER = np.radians([-40.0, -120.0, -30.0]), np.radians([30.0, 0.0, 120.0])
MAX_TORQUE = np.array([300.0, 400.0, 400.0])


def _run(
    zmp: np.ndarray,
    angle_deg: float = 10.0,
    torque_nm: float = 50.0,
    lost: tuple[float, str] | None = None,
) -> SimulationResult:
    n = len(zmp)
    z3 = np.zeros((n, 3))
    angle = np.tile(np.radians([angle_deg, -angle_deg, angle_deg]), (n, 1))
    torque = np.tile([torque_nm, -torque_nm, torque_nm], (n, 1))
    return SimulationResult(
        exercise="synthetic",
        scenario="nominal",
        references="keyframe",
        joint_names=("ankle_pitch", "knee_pitch", "hip_pitch"),
        support_m=(-0.05, 0.25),
        posture_control=True,
        inhibitor=True,
        strategy="ankle",
        time_s=np.arange(n) * 1e-3,
        angle_rad=angle,
        velocity_rad_s=z3,
        motor_torque_nm=torque,
        patient_torque_nm=z3,
        emg_nm=z3,
        external_torque_nm=z3,
        reference_angle_rad=angle,
        delta_rad=z3,
        offset_rad=z3,
        com_m=np.zeros((n, 2)),
        zmp_x_m=zmp[:, None],
        zmp_est_x_m=zmp[:, None],
        zmp_ref_x_m=np.zeros((n, 1)),
        zmp_plan_x_m=np.zeros((n, 1)),
        com_ref_x_m=np.zeros((n, 1)),
        ground_force_n=np.zeros((n, 2)),
        inhibitor_on=np.zeros(n, dtype=bool),
        lost_at_s=None if lost is None else lost[0],
        lost_direction=None if lost is None else lost[1],
        real_time_factor=1.0,
        seed=0,
    )


INSIDE = np.linspace(-0.02, 0.20, 50)


def test_zmp_region_margin_is_the_distance_to_the_nearest_edge() -> None:
    check = check_zmp_region(_run(INSIDE))
    assert check.passed
    assert check.value == pytest.approx(0.03)  # -0.02 is 3 cm from the heel edge -0.05


@pytest.mark.parametrize(
    ("zmp", "lost"),
    [
        (np.append(INSIDE, -0.051), (0.05, "backward")),
        (np.append(INSIDE, 0.26), (0.05, "forward")),
    ],
)
def test_zmp_outside_the_region_fails(zmp: np.ndarray, lost: tuple[float, str]) -> None:
    check = check_zmp_region(_run(zmp, lost=lost))
    assert not check.passed and check.value < 0
    assert lost[1] in check.detail


def test_joint_limits_pass_inside_and_fail_outside() -> None:
    assert check_joint_limits(_run(INSIDE, angle_deg=10.0), LOWER, UPPER).passed
    out = check_joint_limits(_run(INSIDE, angle_deg=35.0), LOWER, UPPER)  # ankle > 30 deg
    assert not out.passed and "ankle_pitch" in out.detail
    assert out.value == pytest.approx(np.radians(-5.0))


def test_torque_limits_fail_at_saturation() -> None:
    ok = check_torque_limits(_run(INSIDE, torque_nm=150.0), MAX_TORQUE)
    assert ok.passed and ok.value == pytest.approx(0.5)  # 150 of the ankle's 300 N m
    saturated = check_torque_limits(_run(INSIDE, torque_nm=300.0), MAX_TORQUE)
    assert not saturated.passed and "ankle_pitch" in saturated.detail


def test_report_table_and_junit(tmp_path: Path) -> None:
    good = evaluate_run(_run(INSIDE), LOWER, UPPER, MAX_TORQUE)
    bad = dataclasses.replace(
        evaluate_run(
            _run(np.append(INSIDE, 0.26), lost=(0.05, "forward")), LOWER, UPPER, MAX_TORQUE
        ),
        exercise="falls",
    )
    assert good.passed and not bad.passed
    table = format_table([good, bad]).splitlines()
    assert table[0].split()[:5] == ["exercise", "scenario", "ZMP", "min", "m"]
    assert "PASS" in table[1] and "FAIL (zmp_region)" in table[2]
    root = ET.parse(write_junit([good, bad], tmp_path / "junit.xml")).getroot()
    suite = root.find("testsuite")
    assert suite is not None and suite.get("tests") == "6" and suite.get("failures") == "1"
    failed = [case for case in suite.iter("testcase") if case.find("failure") is not None]
    assert [(c.get("classname"), c.get("name")) for c in failed] == [
        ("falls.nominal", "falls / nominal: zmp_region")
    ]
