"""Loading protocols: the shipped catalogue loads, degrees become radians, results are frozen."""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from exotraj.errors import ProtocolError
from exotraj.model.exoskeleton import Exoskeleton
from exotraj.protocol import (
    DEFAULT_RATE_HZ,
    Compliance,
    PatientOverrides,
    Phase,
    Protocol,
    list_exercises,
    load_exercise,
    load_protocol,
    parse_protocol,
    shipped_problems_dir,
    validate_protocol_file,
)

SHIPPED = [name for name, _ in list_exercises()]

#: Degree -> radian conversion is one multiplication: exact to a few ulps.
ANGLE_TOL_RAD = 1e-12


def _minimal(**top: object) -> dict[str, object]:
    """A valid sagittal protocol mapping, as tomllib would return it."""
    mapping: dict[str, object] = {
        "name": "minimal",
        "description": "Bend the knees and stand up again",
        "plane": "sagittal",
        "strategy": "ankle",
        "compliance": {joint: {"stiffness_nm_rad": 300.0, "viscosity_nms_rad": 30.0}
                       for joint in ("hip_pitch", "ankle_pitch", "knee_pitch")},
        "phases": [
            {"duration_s": 2, "posture_deg": {"knee_pitch": -90.0, "ankle_pitch": 10.0},
             "zmp_target_m": 0.05},
            {"duration_s": 1.5},
            {"duration_s": 2.0, "posture_deg": {"knee_pitch": 0.0}, "label": "extend"},
        ],
    }
    mapping.update(top)
    return mapping


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_protocol_loads_and_validates(name: str) -> None:
    """Each shipped file is valid for the default device, and its name is its file stem."""
    path = shipped_problems_dir() / f"{name}.toml"
    assert validate_protocol_file(path) == []
    protocol = load_protocol(path)
    assert protocol.name == path.stem
    assert protocol.source == str(path)
    assert protocol.keyframes_rad.shape == (len(protocol.phases) + 1, len(protocol.joint_names))


def test_the_catalogue_has_the_exercises_of_the_patent() -> None:
    assert set(SHIPPED) == {"quiet_standing", "sit_to_stand", "stand_to_sit", "sit_stand_cycle",
                            "weight_shift", "step_machine", "limits_of_equilibrium"}


@pytest.mark.parametrize("name", ["sit_to_stand", "stand_to_sit", "sit_stand_cycle"])
def test_sit_stand_transitions_take_a_rehabilitation_time(name: str) -> None:
    """sanity.md 7.1: exoskeleton STS takes ~3 s (natural 1.7-2.3 s). With a chair (issue 12),
    the seated posture is a natural one: shanks forward, knee and hip about 90 deg, the trunk
    (ankle + knee + hip pitch) within 15 deg of upright, on the seat; sit_stand_cycle stays
    the patent's chair-less seated squat (shank forward, knee ~-100 deg, hip ~+100..120 deg)."""
    protocol = load_exercise(name)
    moving = [p.duration_s for p in protocol.phases if p.posture_rad]
    seated = protocol.keyframes_rad[0 if name == "sit_to_stand" else -1]
    if name != "sit_to_stand":
        moving = moving[1:]  # the first phase states the standing posture it holds
    if name == "sit_stand_cycle":
        moving = moving[:2]  # down; the way up repeats sit_to_stand's
        seated = protocol.keyframes_rad[3]
    assert 2.0 <= sum(moving) <= 4.0
    ankle, knee, hip = np.degrees(seated)
    if name == "sit_stand_cycle":
        assert protocol.seat is None
        assert 20.0 <= ankle <= 25.0 and -105.0 <= knee <= -95.0 and 100.0 <= hip <= 120.0
        return
    assert protocol.seat is not None
    assert 0.0 < ankle <= 25.0 and -100.0 <= knee <= -85.0 and 85.0 <= hip <= 100.0
    assert abs(ankle + knee + hip) <= 15.0


def test_step_machine_lifts_the_free_foot_by_knee_and_hip() -> None:
    """[0087]-[0092]: single stance on the right foot, left foot up ~0.1 m by its knee and hip."""
    protocol = load_exercise("step_machine")
    assert protocol.plane == "frontal" and protocol.stance == "right"
    assert protocol.free_side == "left"
    assert max(protocol.foot_lifts_m) == pytest.approx(0.10)
    lifted = protocol.keyframes_rad[int(np.argmax(protocol.foot_lifts_m))]
    names = protocol.joint_names
    assert lifted[names.index("left_hip_pitch")] > 0 > lifted[names.index("left_knee_pitch")]
    assert min(protocol.zmp_targets_m) == pytest.approx(-0.10)  # over the right ankle


def test_degrees_in_the_file_are_radians_in_the_protocol() -> None:
    protocol = parse_protocol(_minimal(), "<test>")
    knee = protocol.joint_names.index("knee_pitch")
    assert protocol.phases[0].posture_dict_rad()["knee_pitch"] == pytest.approx(
        -math.pi / 2, abs=ANGLE_TOL_RAD)
    assert protocol.keyframes_rad[1, knee] == pytest.approx(-math.pi / 2, abs=ANGLE_TOL_RAD)


def test_unstated_values_hold_and_the_start_is_standing() -> None:
    protocol = parse_protocol(_minimal(), "<test>")
    assert protocol.joint_names == ("ankle_pitch", "knee_pitch", "hip_pitch")
    expected_deg = [[0, 0, 0], [10, -90, 0], [10, -90, 0], [10, 0, 0]]
    np.testing.assert_allclose(protocol.keyframes_rad, np.radians(expected_deg),
                               atol=ANGLE_TOL_RAD)
    np.testing.assert_allclose(protocol.zmp_targets_m, [0.0, 0.05, 0.05, 0.05])
    np.testing.assert_allclose(protocol.foot_lifts_m, 0.0)
    np.testing.assert_allclose(protocol.start_posture_rad, 0.0)


def test_phase_timing_helpers() -> None:
    protocol = parse_protocol(_minimal(), "<test>")
    assert protocol.duration_s == pytest.approx(5.5)
    np.testing.assert_allclose(protocol.phase_start_times_s, [0.0, 2.0, 3.5])
    np.testing.assert_allclose(protocol.keyframe_times_s, [0.0, 2.0, 3.5, 5.5])
    assert isinstance(protocol.phases[0].duration_s, float)


def test_defaults_and_compliance_order() -> None:
    """rate_hz defaults to 200 Hz; compliance is stored in joint order whatever the file order."""
    protocol = parse_protocol(_minimal(), "<test>")
    assert protocol.rate_hz == DEFAULT_RATE_HZ == 200.0
    assert protocol.patient == PatientOverrides() and protocol.patient.is_empty
    assert tuple(c.joint for c in protocol.compliance) == protocol.joint_names
    np.testing.assert_allclose(protocol.stiffness_nm_rad, 300.0)
    np.testing.assert_allclose(protocol.viscosity_nms_rad, 30.0)
    assert protocol.compliance_of("knee_pitch").time_constant_s == pytest.approx(0.1)


def test_patient_overrides_are_kept() -> None:
    patient = {"height_m": 1.62, "mass_kg": 58, "sex": "female", "table": "deleva"}
    protocol = parse_protocol(_minimal(patient=patient, rate_hz=500), "<test>")
    assert protocol.patient == PatientOverrides(1.62, 58.0, "female", "deleva")
    assert protocol.rate_hz == 500.0


def test_protocol_and_its_parts_are_frozen() -> None:
    protocol = parse_protocol(_minimal(), "<test>")
    with pytest.raises(dataclasses.FrozenInstanceError):
        protocol.name = "other"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        protocol.phases[0].duration_s = 1.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        protocol.compliance[0].stiffness_nm_rad = 1.0  # type: ignore[misc]
    assert isinstance(protocol.phases, tuple) and isinstance(protocol.compliance, tuple)
    assert isinstance(protocol.phases[0].posture_rad, tuple)
    for array in (protocol.keyframes_rad, protocol.zmp_targets_m, protocol.phase_start_times_s,
                  protocol.stiffness_nm_rad):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    hash(protocol)  # frozen all the way down


def test_the_device_decides_the_joint_ranges() -> None:
    """A keyframe valid on the default device fails on one with a smaller knee range."""
    joints = dict(Exoskeleton().joints)
    joints["knee_pitch"] = dataclasses.replace(joints["knee_pitch"], lower_rad=math.radians(-80))
    stiff_knee = Exoskeleton(joints=joints)
    parse_protocol(_minimal(), "<test>")
    with pytest.raises(ProtocolError, match=r"knee_pitch = -90\.0 is outside the joint's range "
                                            r"-80\.\.5 deg"):
        parse_protocol(_minimal(), "<test>", stiff_knee)


def test_dataclasses_validate_themselves() -> None:
    """Built in code, without a file: the same rules, named by field."""
    with pytest.raises(ProtocolError, match=r"Phase\.duration_s = 0 .*> 0"):
        Phase(duration_s=0)
    with pytest.raises(ProtocolError, match=r"Compliance\.viscosity_nms_rad = -1"):
        Compliance("knee_pitch", 100.0, -1)
    with pytest.raises(ProtocolError, match=r"PatientOverrides\.height_m = 2\.5 is outside"):
        PatientOverrides(height_m=2.5)
    compliance = tuple(Compliance(j, 100.0, 10.0) for j in ("ankle_pitch", "knee_pitch",
                                                             "hip_pitch"))
    with pytest.raises(ProtocolError, match=r"names \['left_knee_pitch'\]"):
        Protocol("bad", "Bad", "sagittal", "ankle",
                 (Phase(1.0, posture_rad=(("left_knee_pitch", -0.5),)),), compliance)
    with pytest.raises(ProtocolError, match=r"Protocol\.stance = None is invalid"):
        Protocol("bad", "Bad", "frontal", "hip", (Phase(1.0, support="double"),), compliance)
    protocol = Protocol("ok", "Fine", "sagittal", "hip", [Phase(1.0)], compliance)
    assert protocol.phases == (Phase(1.0),)


def test_the_annotated_readme_example_is_a_valid_protocol() -> None:
    """problems/README.md's complete example parses and validates, so it cannot rot."""
    readme = (Path(__file__).parents[2] / "problems" / "README.md").read_text()
    example = re.search(r"```toml\n(.*?)```", readme, re.DOTALL)
    assert example is not None
    protocol = parse_protocol(tomllib.loads(example.group(1)), "README.md")
    assert protocol.name == "sit_to_stand"
    assert not protocol.patient.is_empty


def test_a_sagittal_protocol_refuses_frontal_phase_fields() -> None:
    """Even a zero start target of the other plane is refused (0.0 is a stated value)."""
    compliance = tuple(Compliance(j, 100.0, 10.0) for j in ("ankle_pitch", "knee_pitch",
                                                             "hip_pitch"))
    for phase in (Phase(1.0, start_zmp_target_y_m=0.0), Phase(1.0, support="single"),
                  Phase(1.0, foot_lift_m=0.0)):
        with pytest.raises(ProtocolError, match=r"is invalid with plane 'sagittal'"):
            Protocol("bad", "Bad", "sagittal", "ankle", (phase,), compliance)


def test_stop_is_read_from_the_file_and_defaults_to_false() -> None:
    """``stop = true`` ends a phase at rest (problems/README.md); a phase without it is a
    way-point. Only a boolean is a stop (``Phase`` refuses 1)."""
    text = (Path(__file__).parent / "bad" / "stop_not_boolean.toml").read_text()
    protocol = parse_protocol(tomllib.loads(text.replace('stop = "yes"', "stop = true")), "<t>")
    assert [phase.stop for phase in protocol.phases] == [True, False]
    with pytest.raises(ProtocolError, match=r"Phase\.stop = 1 is invalid: expected True or "):
        Phase(1.0, stop=1)  # type: ignore[arg-type]
