"""Bad protocol files: each problem is reported with the file, key path, value and what is allowed.

Each file under ``bad/`` has exactly one problem (``several_problems.toml`` has seven); the table
gives the regular expression its one message must match after ``<file>: ``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from exotraj.errors import ProtocolError
from exotraj.model.exoskeleton import Exoskeleton, Footplate
from exotraj.protocol import (
    load_protocol,
    parse_protocol,
    support_region_m,
    validate_protocol_file,
)

BAD = Path(__file__).parent / "bad"

#: file stem -> the message after "<path>: " (a regular expression).
CASES = {
    "syntax_error": r"TOML syntax error: .*\(at line 18, column 13\)",
    "not_utf8": r"is not UTF-8 text",
    "unknown_key": r'phases\[1\]\.zmp_traget_m = 0\.05 is not a key of a sagittal phase '
                   r'\(did you mean "zmp_target_m"\?\); allowed: label, duration_s, ',
    "unknown_top_key": r'rate = 200 is not a key of a protocol file .*\(did you mean "rate_hz"\?\)',
    "compliance_unknown_key": r"compliance\.knee_pitch\.damping = 3\.0 is not a key of a "
                              r"compliance entry; allowed: stiffness_nm_rad, viscosity_nms_rad",
    "patient_unknown_key": r'patient\.heigth_m = 1\.75 is not a key .*did you mean "height_m"',
    "foot_lift_in_sagittal": r'phases\[0\]\.foot_lift_m = 0\.05 is not a key of a sagittal phase '
                             r'\(it is for plane = "frontal"\)',
    "zmp_key_of_other_plane": r'phases\[0\]\.zmp_target_y_m = 0\.0 is not a key of a sagittal '
                              r'phase \(it is for plane = "frontal"; did you mean "zmp_target_m"',
    "stance_in_sagittal": r'stance = "right" is not a key of a protocol file with plane = '
                          r'"sagittal" \(it is for plane = "frontal"\)',
    "wrong_type_duration": r'phases\[1\]\.duration_s = "2\.0" has the wrong type: expected a '
                           r"number, got a string",
    "wrong_type_phases": r"phases = \{ duration_s = 1\.0 \} has the wrong type: expected an array "
                         r"of tables \(\[\[phases\]\]\), got a table",
    "compliance_wrong_type": r"compliance\.knee_pitch = 300\.0 has the wrong type: expected a "
                             r"table",
    "posture_wrong_type": r'phases\[1\]\.posture_deg\.knee_pitch = "bent" has the wrong type: '
                          r"expected a number \[deg\], got a string",
    "zero_duration": r"phases\[0\]\.duration_s = 0 is not allowed: expected a number > 0 \[s\]",
    "negative_duration": r"phases\[0\]\.duration_s = -1\.5 is not allowed: expected a number > 0",
    "nan_duration": r"phases\[0\]\.duration_s = nan is not allowed: expected a finite number",
    "inf_duration": r"phases\[0\]\.duration_s = inf is not allowed: expected a finite number",
    "too_fast": r"phases\[1\]\.duration_s = 0\.2 is too short: knee_pitch moves 100 deg, .* "
                r"above the motor's 5 rad/s; allowed: duration_s >= 0\.35",
    "unknown_joint": r'phases\[1\]\.posture_deg\.knee = -10\.0 is not a joint of the sagittal '
                     r'model \(did you mean "knee_pitch"\?\); allowed: ankle_pitch, knee_pitch, '
                     r"hip_pitch",
    "joint_of_other_model": r"phases\[1\]\.posture_deg\.right_knee_pitch = -20\.0 is not a joint "
                            r'of the frontal model with stance = "right" \(did you mean '
                            r'"left_knee_pitch"\?\)',
    "angle_out_of_range": r"phases\[1\]\.posture_deg\.knee_pitch = -130\.0 is outside the "
                          r"joint's range -120\.\.5 deg",
    "zmp_outside_sagittal": r"phases\[2\]\.zmp_target_m = 0\.31 is outside the support region "
                            r"-0\.05\.\.0\.25",
    "zmp_behind_heel": r"phases\[1\]\.zmp_target_m = -0\.08 is outside the support region "
                       r"-0\.05\.\.0\.25 m",
    "zmp_outside_double": r"phases\[3\]\.zmp_target_y_m = 0\.2 is outside the support region "
                          r"-0\.15\.\.0\.15 m \(double stance",
    "zmp_outside_single": r"phases\[1\]\.zmp_target_y_m = -0\.02 is outside the support region "
                          r"-0\.15\.\.-0\.05 m \(single stance on the right footplate",
    "single_before_weight_shift": r'phases\[1\]\.support = "single" starts with the ZMP target at '
                                  r"y = 0 m, outside the right footplate -0\.15\.\.-0\.05 m",
    "double_with_foot_up": r'phases\[3\]\.support = "double" starts with the free foot 0\.05 m up',
    "foot_lift_in_double": r'phases\[0\]\.foot_lift_m = 0\.05 is not allowed with support = '
                           r'"double": expected 0',
    "foot_lift_too_high": r"phases\[1\]\.foot_lift_m = 0\.4 is outside the allowed range "
                          r"0\.\.0\.25 m",
    "start_posture_late": r"phases\[2\]\.start_posture_deg = \{ knee_pitch = -20\.0 \} is only "
                          r"allowed in phases\[0\]",
    "missing_name": r"name is missing: the exercise name",
    "missing_duration": r"phases\[1\]\.duration_s is missing: the phase duration \[s\]",
    "missing_phases": r"phases is missing",
    "empty_phases": r"phases = \[\] is empty: expected at least one \[\[phases\]\] table",
    "missing_compliance_joint": r"compliance\.hip_pitch is missing: every joint of the sagittal "
                                r"model needs",
    "missing_stance": r'stance is missing \(required with plane = "frontal"\): .*"right", "left"',
    "seat_height": r"seat\.height_m = 1\.2 is outside the allowed range 0\.3\.\.0\.8 m$",
    "seat_support_unknown": r'phases\[0\]\.support = "sear" is not allowed: expected one of '
                            r'"feet", "seat" \(did you mean "seat"\?\)',
    "seat_in_frontal": r'seat = .* is not a key of a protocol file with plane = "frontal" '
                       r'\(it is for plane = "sagittal"\)',
    "missing_support": r'phases\[0\]\.support is missing \(required with plane = "frontal"\): '
                       r'.*"double", "single"',
    "stiffness_too_high": r"compliance\.knee_pitch\.stiffness_nm_rad = 1000000000000\.0 is "
                          r"outside the therapist's range 1\.\.100000 N m/rad$",
    "stiffness_too_low": r"compliance\.knee_pitch\.stiffness_nm_rad = 1e-12 is outside the "
                         r"therapist's range 1\.\.100000 N m/rad$",
    "viscosity_too_high": r"compliance\.ankle_pitch\.viscosity_nms_rad = 1000000000000\.0 is "
                          r"outside the therapist's range 0\.1\.\.10000 N m s/rad$",
    "viscosity_too_low": r"compliance\.ankle_pitch\.viscosity_nms_rad = 1e-12 is outside the "
                         r"therapist's range 0\.1\.\.10000 N m s/rad$",
    "name_not_stem": r'name = "sit_to_stand" is not allowed: expected "name_not_stem", the file '
                     r"stem \(rename the file to sit_to_stand\.toml or set "
                     r'name = "name_not_stem"\)$',
    "too_long": r"phases last 3601 s in all \(the sum of their duration_s\), above the maximum "
                r"3600 s \(an hour, the longest plan measured within 1 GB of memory\); "
                r"split it into exercises of at most 3600 s$",
    "stiffness_zero": r"compliance\.knee_pitch\.stiffness_nm_rad = 0\.0 is not allowed: expected "
                      r"a number > 0 \[N m/rad\]",
    "viscosity_negative": r"compliance\.hip_pitch\.viscosity_nms_rad = -5\.0 is not allowed: "
                          r"expected a number > 0 \[N m s/rad\]",
    "rate_too_low": r"rate_hz = 20 is outside the allowed range 50\.\.1000 Hz",
    "rate_too_high": r"rate_hz = 5000 is outside the allowed range 50\.\.1000 Hz",
    "plane_unknown": r'plane = "sagital" is not allowed: expected one of "sagittal", "frontal" '
                     r'\(did you mean "sagittal"\?\)',
    "strategy_unknown": r'strategy = "knee" is not allowed: expected one of "ankle", "hip"',
    "stance_unknown": r'stance = "centre" is not allowed: expected one of "right", "left"',
    "name_invalid": r'name = "Sit To Stand" is not allowed: expected lowercase letters',
    "description_multiline": r"description = .* is not allowed: expected one line of text",
    "stop_not_boolean": r'phases\[0\]\.stop = "yes" has the wrong type: expected a boolean '
                        r"\(true or false\), got a string$",
    "patient_height": r"patient\.height_m = 3\.1 is outside the allowed range 1\.\.2\.3 m",
    "patient_mass": r"patient\.mass_kg = 10\.0 is outside the allowed range 20\.\.250 kg",
    "patient_sex": r'patient\.sex = "unknown" is not allowed: expected one of "male", "female"',
    "patient_table": r'patient\.table = "dempster" is not allowed: expected one of "winter", '
                     r'"deleva"',
}

SEVERAL = [
    r"rate_hz = 5000 is outside the allowed range 50\.\.1000 Hz",
    r"patient\.height_m = 3\.1 is outside the allowed range 1\.\.2\.3 m",
    r"compliance\.hip_pitch\.stiffness_nm_rad = -1\.0 is not allowed",
    r"phases\[0\]\.duration_s = 0 is not allowed",
    r'phases\[1\]\.duraton = 2\.0 is not a key of a sagittal phase \(did you mean "duration_s"',
    r"phases\[1\]\.posture_deg\.knee_pitch = -130\.0 is outside the joint's range",
    r"phases\[2\]\.zmp_target_m = 0\.31 is outside the support region -0\.05\.\.0\.25",
]


#: The bad files that follow every rule of the protocol but fail the plan's static pre-checks
#: (``tests/protocol/test_verdict.py`` checks their messages).
STATIC = {"cog_outside_margin", "torque_heavy_squat", "too_fast_minimum_jerk"}


def test_every_bad_file_has_a_case_and_every_case_a_file() -> None:
    stems = {path.stem for path in BAD.glob("*.toml")}
    assert stems == set(CASES) | {"several_problems"} | STATIC


@pytest.mark.parametrize(("stem", "message"), sorted(CASES.items()))
def test_a_bad_file_raises_one_problem_naming_file_key_value_and_allowed(
        stem: str, message: str) -> None:
    path = BAD / f"{stem}.toml"
    with pytest.raises(ProtocolError, match=re.escape(f"{path}: ") + message) as raised:
        load_protocol(path)
    assert len(raised.value.problems) == 1, raised.value.problems
    assert isinstance(raised.value, ValueError)


def test_every_problem_of_a_file_is_reported_at_once() -> None:
    path = BAD / "several_problems.toml"
    problems = validate_protocol_file(path)
    assert len(problems) == len(SEVERAL), problems
    for expected in SEVERAL:
        pattern = re.compile(re.escape(f"{path}: ") + expected)
        assert any(pattern.match(line) for line in problems), (expected, problems)
    with pytest.raises(ProtocolError) as raised:
        load_protocol(path)
    assert str(raised.value) == "\n".join(problems)  # one line per problem


def test_a_missing_file_is_reported_with_its_path(tmp_path: Path) -> None:
    path = tmp_path / "nothing_here.toml"
    with pytest.raises(ProtocolError, match=re.escape(f"{path}: cannot be read")):
        load_protocol(path)


def test_parse_protocol_names_its_source() -> None:
    with pytest.raises(ProtocolError, match=r"^<therapist UI>: name is missing"):
        parse_protocol({}, "<therapist UI>")


def test_a_bad_plane_still_reports_the_other_problems() -> None:
    """An unknown plane hides the joint checks, but not the plane-free ones."""
    mapping = {"name": "x", "description": "x", "plane": "sideways", "strategy": "ankle",
               "compliance": {}, "phases": [{"duration_s": -1}], "rate_hz": 1}
    problems = []
    try:
        parse_protocol(mapping, "<test>")
    except ProtocolError as err:
        problems = err.problems
    assert [p.split(" ")[1] for p in problems] == ["plane", "rate_hz", "phases[0].duration_s"]


def _left_stance(zmp_single_y_m: float) -> dict[str, object]:
    joints = ("left_ankle_roll", "left_hip_roll", "right_hip_roll", "right_hip_pitch",
              "right_knee_pitch")
    return {
        "name": "left", "description": "Weight onto the left foot", "plane": "frontal",
        "stance": "left", "strategy": "hip",
        "compliance": {j: {"stiffness_nm_rad": 300.0, "viscosity_nms_rad": 30.0} for j in joints},
        "phases": [
            {"duration_s": 2.0, "support": "double", "zmp_target_y_m": 0.10,
             "posture_deg": {"left_ankle_roll": -8.0, "left_hip_roll": 8.0,
                             "right_hip_roll": -8.0}},
            {"duration_s": 1.0, "support": "single", "zmp_target_y_m": zmp_single_y_m,
             "foot_lift_m": 0.05, "posture_deg": {"right_hip_pitch": 30.0,
                                                  "right_knee_pitch": -55.0}},
            {"duration_s": 1.0, "support": "single", "foot_lift_m": 0.0},
        ],
    }


def test_stance_on_the_left_foot_mirrors_joints_and_support_region() -> None:
    """Stance left: the left ankle at y = +0.10 m, free right leg; the region is mirrored."""
    protocol = parse_protocol(_left_stance(0.12), "<test>")
    assert protocol.joint_names[0] == "left_ankle_roll" and protocol.free_side == "right"
    with pytest.raises(ProtocolError, match=r"phases\[1\]\.zmp_target_y_m = -0\.1 is outside the "
                                            r"support region 0\.05\.\.0\.15 m \(single stance on "
                                            r"the left footplate, ankle at y = 0\.1\)"):
        parse_protocol(_left_stance(-0.1), "<test>")


def test_support_regions_follow_the_footplate() -> None:
    """A wider plate widens every region: the checks use the device, not constants."""
    wide = Footplate(heel_m=0.08, toe_m=0.30, width_m=0.16, ankle_separation_m=0.30)
    assert support_region_m(wide, "sagittal")[:2] == (-0.08, 0.30)
    assert support_region_m(wide, "frontal", "right", "double")[:2] == pytest.approx((-0.23, 0.23))
    assert support_region_m(wide, "frontal", "right", "single")[:2] == pytest.approx((-0.23, -0.07))
    assert support_region_m(wide, "frontal", "left", "single")[:2] == pytest.approx((0.07, 0.23))
    with pytest.raises(ProtocolError, match="support_region_m"):
        support_region_m(wide, "frontal", "right", None)
    with pytest.raises(ProtocolError, match=r"zmp_target_y_m = 0\.2 is outside"):
        parse_protocol(_left_stance(0.20), "<test>")
    parse_protocol(_left_stance(0.20), "<test>", Exoskeleton(footplate=wide))
