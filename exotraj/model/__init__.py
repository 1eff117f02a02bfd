"""Model layer: patient anthropometry -> URDF -> Pinocchio -> CasADi functions -> linear plant."""

from __future__ import annotations

from typing import TYPE_CHECKING

from exotraj._lazy import lazy_exports

if TYPE_CHECKING:
    from exotraj.model.device_urdf import DEVICE_JOINT_NAMES, build_device_urdf
    from exotraj.model.exoskeleton import (
        JOINT_KINDS,
        Exoskeleton,
        Footplate,
        FrameSegment,
        HipHousing,
        JointSpec,
    )
    from exotraj.model.from_urdf import (
        HumanUrdfLayout,
        TableComparison,
        UrdfPatient,
        compare_with_table,
        human_description_urdf,
        read_urdf_patient,
    )
    from exotraj.model.linear_plant import (
        ATTITUDE_MAP,
        GRAVITY_M_S2,
        JointSpacePlant,
        LinkAttitudePlant,
        StateSpace,
        case_study_plant,
    )
    from exotraj.model.linearize import check_within_limits, forward_dynamics, linearize
    from exotraj.model.patient import BodySegments, Patient, Segment
    from exotraj.model.robot import Robot, check_urdf, load_robot, robot_from_xml
    from exotraj.model.seat import Seat, knee_height_m
    from exotraj.model.symbolic import FastFunction, SymbolicModel
    from exotraj.model.urdf import (
        MODEL_NAMES,
        UrdfModel,
        build_frontal_urdf,
        build_sagittal_urdf,
        build_urdf,
        write_urdfs,
    )

#: Each public name -> the module that defines it, imported on first use (PEP 562), so
#: that importing one light submodule does not import the whole stage.
_HOMES = {
    "DEVICE_JOINT_NAMES": "exotraj.model.device_urdf",
    "build_device_urdf": "exotraj.model.device_urdf",
    "JOINT_KINDS": "exotraj.model.exoskeleton",
    "Exoskeleton": "exotraj.model.exoskeleton",
    "Footplate": "exotraj.model.exoskeleton",
    "FrameSegment": "exotraj.model.exoskeleton",
    "HipHousing": "exotraj.model.exoskeleton",
    "JointSpec": "exotraj.model.exoskeleton",
    "HumanUrdfLayout": "exotraj.model.from_urdf",
    "TableComparison": "exotraj.model.from_urdf",
    "UrdfPatient": "exotraj.model.from_urdf",
    "compare_with_table": "exotraj.model.from_urdf",
    "human_description_urdf": "exotraj.model.from_urdf",
    "read_urdf_patient": "exotraj.model.from_urdf",
    "ATTITUDE_MAP": "exotraj.model.linear_plant",
    "GRAVITY_M_S2": "exotraj.model.linear_plant",
    "JointSpacePlant": "exotraj.model.linear_plant",
    "LinkAttitudePlant": "exotraj.model.linear_plant",
    "StateSpace": "exotraj.model.linear_plant",
    "case_study_plant": "exotraj.model.linear_plant",
    "check_within_limits": "exotraj.model.linearize",
    "forward_dynamics": "exotraj.model.linearize",
    "linearize": "exotraj.model.linearize",
    "BodySegments": "exotraj.model.patient",
    "Patient": "exotraj.model.patient",
    "Segment": "exotraj.model.patient",
    "Robot": "exotraj.model.robot",
    "check_urdf": "exotraj.model.robot",
    "load_robot": "exotraj.model.robot",
    "robot_from_xml": "exotraj.model.robot",
    "Seat": "exotraj.model.seat",
    "knee_height_m": "exotraj.model.seat",
    "FastFunction": "exotraj.model.symbolic",
    "SymbolicModel": "exotraj.model.symbolic",
    "MODEL_NAMES": "exotraj.model.urdf",
    "UrdfModel": "exotraj.model.urdf",
    "build_frontal_urdf": "exotraj.model.urdf",
    "build_sagittal_urdf": "exotraj.model.urdf",
    "build_urdf": "exotraj.model.urdf",
    "write_urdfs": "exotraj.model.urdf",
}

__getattr__, __dir__ = lazy_exports(__name__, _HOMES)

__all__ = [
    "ATTITUDE_MAP",
    "DEVICE_JOINT_NAMES",
    "GRAVITY_M_S2",
    "JOINT_KINDS",
    "MODEL_NAMES",
    "BodySegments",
    "Exoskeleton",
    "FastFunction",
    "Footplate",
    "FrameSegment",
    "HipHousing",
    "HumanUrdfLayout",
    "JointSpacePlant",
    "JointSpec",
    "LinkAttitudePlant",
    "Patient",
    "Robot",
    "Seat",
    "Segment",
    "StateSpace",
    "SymbolicModel",
    "TableComparison",
    "UrdfModel",
    "UrdfPatient",
    "build_device_urdf",
    "build_frontal_urdf",
    "build_sagittal_urdf",
    "build_urdf",
    "case_study_plant",
    "check_urdf",
    "check_within_limits",
    "compare_with_table",
    "forward_dynamics",
    "human_description_urdf",
    "knee_height_m",
    "linearize",
    "load_robot",
    "read_urdf_patient",
    "robot_from_xml",
    "write_urdfs",
]
