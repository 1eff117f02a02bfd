"""Patients read from a full-body URDF (example-robot-data's human_description)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from exotraj.errors import ModelError
from exotraj.model import (
    Exoskeleton,
    compare_with_table,
    human_description_urdf,
    load_robot,
    read_urdf_patient,
    write_urdfs,
)
from exotraj.model.from_urdf import standing_com_height_m


@pytest.fixture(scope="module")
def human():
    return read_urdf_patient(human_description_urdf())


def test_segments_are_the_urdfs_own_masses(human) -> None:
    """Thigh 9.22, shank 3.6, foot 0.9 kg per leg in the URDF; HAT = everything else."""
    model = pin.buildModelFromUrdf(str(human_description_urdf()))
    total = sum(i.mass for i in model.inertias)
    assert human.mass_kg == pytest.approx(total)
    assert human.body.thigh.mass_kg == pytest.approx(9.22)
    assert human.body.shank.mass_kg == pytest.approx(3.6)
    assert human.body.foot.mass_kg == pytest.approx(0.9)
    assert human.body.total_mass_kg == pytest.approx(total, rel=1e-12)
    # Joint centres of the URDF: hip-knee 0.439 m, knee-ankle 0.440 m, hips 0.164 m apart.
    assert human.body.thigh.length_m == pytest.approx(0.439, abs=1e-9)
    assert human.body.shank.length_m == pytest.approx(0.440, abs=1e-9)
    assert human.body.hip_separation_m == pytest.approx(0.164, abs=1e-9)
    assert all(v == pytest.approx(0.0) for v in human.leg_asymmetry_kg.values())


def test_models_from_the_urdf_carry_its_mass(human, tmp_path: Path) -> None:
    exo = Exoskeleton()
    paths = write_urdfs(human.body, exo, tmp_path)
    for path in paths.values():
        assert load_robot(path).total_mass_kg == pytest.approx(human.mass_kg + exo.total_mass_kg)


def test_sagittal_cog_of_the_urdf_patient_matches_its_segments(human, tmp_path: Path) -> None:
    """The whole-body COG height of the paired model (device massless) = segment sum."""
    from exotraj.model import FrameSegment, build_urdf, robot_from_xml

    bare = Exoskeleton(foot=FrameSegment(0.0), shank=FrameSegment(0.0),
                       thigh=FrameSegment(0.0), pelvis=FrameSegment(0.0))
    robot = robot_from_xml(build_urdf("sagittal", human.body, bare).xml, "human")
    assert robot.com(np.zeros(3))[2] == pytest.approx(standing_com_height_m(human.body),
                                                      abs=1e-8)


def test_comparison_with_winter_reports_the_differences(human) -> None:
    comparison = compare_with_table(human, table="winter")
    rows = {name: (a, b) for name, a, b in comparison.rows}
    assert rows["thigh_mass_kg"][0] == pytest.approx(9.22)
    # Winter's thigh at 74.7 kg: 0.100 M; HAT 0.678 M.
    assert rows["thigh_mass_kg"][1] == pytest.approx(0.100 * human.mass_kg, rel=1e-3)
    assert rows["hat_mass_kg"][1] == pytest.approx(0.678 * human.mass_kg, rel=1e-3)
    # Both standing COG heights are near 0.55-0.59 H (textbook range).
    for value in rows["standing_com_height_m"]:
        assert 0.54 < value / comparison.height_m < 0.60
    assert "standing_com_height_m" in comparison.format()


def test_a_urdf_without_legs_is_refused(tmp_path: Path) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text("""<robot name="arm"><link name="base"/>
<link name="upper"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0"
ixz="0" iyz="0"/></inertial></link><joint name="j" type="revolute"><parent link="base"/>
<child link="upper"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
</joint></robot>""")
    with pytest.raises(ModelError, match="no links found for left thigh"):
        read_urdf_patient(urdf)
