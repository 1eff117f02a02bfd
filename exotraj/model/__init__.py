"""Model layer: patient anthropometry -> URDF -> Pinocchio -> CasADi functions -> linear plant."""

from exotraj.model.exoskeleton import JOINT_KINDS, Exoskeleton, Footplate, FrameSegment, JointSpec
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
from exotraj.model.symbolic import FastFunction, SymbolicModel
from exotraj.model.urdf import (
    MODEL_NAMES,
    UrdfModel,
    build_frontal_urdf,
    build_sagittal_urdf,
    build_urdf,
    write_urdfs,
)

__all__ = [
    "ATTITUDE_MAP",
    "GRAVITY_M_S2",
    "JOINT_KINDS",
    "MODEL_NAMES",
    "BodySegments",
    "Exoskeleton",
    "FastFunction",
    "Footplate",
    "FrameSegment",
    "HumanUrdfLayout",
    "JointSpacePlant",
    "JointSpec",
    "LinkAttitudePlant",
    "Patient",
    "Robot",
    "Segment",
    "StateSpace",
    "SymbolicModel",
    "TableComparison",
    "UrdfModel",
    "UrdfPatient",
    "build_frontal_urdf",
    "build_sagittal_urdf",
    "build_urdf",
    "case_study_plant",
    "check_urdf",
    "check_within_limits",
    "compare_with_table",
    "forward_dynamics",
    "human_description_urdf",
    "linearize",
    "load_robot",
    "read_urdf_patient",
    "robot_from_xml",
    "write_urdfs",
]
