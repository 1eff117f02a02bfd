"""The exoskeleton: frame masses, footplate, joint ranges and actuators.

Everything is per leg unless the name says otherwise; the sagittal model pairs the legs and so
doubles the leg frames' masses and the sagittal motors' torque limits. SI units and radians
inside; the defaults are written in degrees where a therapist would read them, converted here.

Sign conventions (all joints turn about +y for pitch, +x for roll; x forward, y left, z up):
- ``ankle_pitch`` > 0: the shank tilts forward (dorsiflexion).
- ``knee_pitch`` < 0: knee flexion (the thigh turns back relative to the shank), as in
  OpenSim's gait2392; 0 is the straight knee.
- ``hip_pitch`` > 0: hip flexion (the trunk turns forward relative to the thigh).
- ``*_hip_roll`` / ``*_ankle_roll`` > 0: the distal link turns toward -y (to the right).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from exotraj.errors import PatientError

__all__ = ["JOINT_KINDS", "JOINT_RANGE_TOLERANCE_RAD", "Exoskeleton", "FrameSegment",
           "Footplate", "HipHousing", "JointSpec", "within_joint_range"]

#: The kinds of joint the device has; URDF joint names are these, prefixed by the side
#: (``right_``/``left_``) in the frontal models and unprefixed in the paired sagittal model.
JOINT_KINDS = ("ankle_pitch", "ankle_roll", "knee_pitch", "hip_pitch", "hip_roll")


#: Joint ranges are CLOSED: an angle AT a limit is inside, everywhere (protocol validation,
#: planning, linearization, simulation). The device's limits are its end stops, which the
#: joint can reach, and therapists write round limits ("knee_pitch = -120"). The tolerance
#: [rad] absorbs the round-off between a limit written in degrees and the same limit after
#: degree -> radian conversion and the URDF's 10 significant digits (<= 5e-10 rad for
#: |angle| < 2.4 rad), and is far below the encoders' 1e-3 rad.
JOINT_RANGE_TOLERANCE_RAD = 1e-9


def within_joint_range(angle_rad: float | np.ndarray, lower_rad: float | np.ndarray,
                       upper_rad: float | np.ndarray) -> bool | np.ndarray:
    """True where ``lower_rad <= angle_rad <= upper_rad`` [rad], within
    ``JOINT_RANGE_TOLERANCE_RAD``: the one joint-range rule of exotraj (a bool for scalars,
    else an array of bools)."""
    inside = ((np.asarray(lower_rad) - JOINT_RANGE_TOLERANCE_RAD <= np.asarray(angle_rad))
              & (np.asarray(angle_rad) <= np.asarray(upper_rad) + JOINT_RANGE_TOLERANCE_RAD))
    return bool(inside) if np.ndim(inside) == 0 else inside


def _check_positive(field_name: str, value: float, *, allow_zero: bool = False) -> None:
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise PatientError(field_name, value, f"a finite number {bound}")


@dataclass(frozen=True, slots=True)
class FrameSegment:
    """The exoskeleton frame along one body segment (one leg).

    mass_kg: frame mass [kg]; com_fraction: its COM along the segment, as a fraction of the
    segment length from the proximal joint of the chain rooted at the ankle (the lower end when
    standing); radius_of_gyration_fraction: about its COM, as a fraction of the segment length.
    """

    mass_kg: float
    com_fraction: float = 0.5
    radius_of_gyration_fraction: float = 0.3

    def __post_init__(self) -> None:
        _check_positive("FrameSegment.mass_kg", self.mass_kg, allow_zero=True)
        for name in ("com_fraction", "radius_of_gyration_fraction"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise PatientError(f"FrameSegment.{name}", value, "a fraction in 0..1")


@dataclass(frozen=True, slots=True)
class Footplate:
    """The footplate each foot is bound to; the support region of the ZMP ([0099]).

    heel_m: how far the plate reaches behind the ankle axis [m]; toe_m: ahead of it [m];
    width_m: full width, centred on the ankle [m]; ankle_separation_m: lateral distance
    between the two ankle axes in double stance [m].
    """

    heel_m: float = 0.05
    toe_m: float = 0.25
    width_m: float = 0.10
    ankle_separation_m: float = 0.20

    def __post_init__(self) -> None:
        for name in ("heel_m", "toe_m", "width_m", "ankle_separation_m"):
            _check_positive(f"Footplate.{name}", getattr(self, name))

    @property
    def sagittal_support_m(self) -> tuple[float, float]:
        """ZMP region along x [m], ankle at 0: (-heel, +toe) = (-0.05, 0.25) by default."""
        return (-self.heel_m, self.toe_m)

    @property
    def frontal_half_width_m(self) -> float:
        """Half the plate width [m]: the frontal support around a stance ankle."""
        return 0.5 * self.width_m


@dataclass(frozen=True, slots=True)
class HipHousing:
    """The hip-pitch motor and its housing, one per side, between the hip roll and pitch joints.

    It is part of the ``pelvis`` frame's mass (not extra mass): with the hip roll locked (the
    sagittal model) it moves with the trunk. ``pelvis_mass_fraction``: each housing's share of
    the pelvis frame's mass (the default 1/6: 1 kg of the 6 kg frame). A solid cylinder along
    the hip pitch axis (y): radius_m and width_m [m]; its centre ``lateral_offset_m`` [m]
    outward of the hip joint centre along that axis. The default 0 puts its COM on both hip
    axes (a motor coaxial with the pitch joint, balanced about the roll axis): the frontal
    models' COG and gravity torques are then those of a housing on the pelvis, and only the
    roll block of their mass matrix changes (by the housing's own moment, 9e-4 kg m^2). A
    housing beside the thigh (0.10 m) adds m g d = 0.98 N m at each hip roll, and the frontal
    weight_shift scheduled design of ``tests/control/frontal/test_designed.py`` then has an
    unstable blended loop in the lift (a +0.83 rad/s pole at 4.5 s): a device with an offset
    housing needs that design revisited.
    """

    pelvis_mass_fraction: float = 1.0 / 6.0
    lateral_offset_m: float = 0.0
    radius_m: float = 0.05
    width_m: float = 0.06

    def __post_init__(self) -> None:
        fraction = self.pelvis_mass_fraction
        if not (math.isfinite(fraction) and 0.0 <= fraction < 0.5):
            raise PatientError("HipHousing.pelvis_mass_fraction", self.pelvis_mass_fraction,
                               "a fraction in 0..0.5 (two housings are part of the pelvis frame)")
        _check_positive("HipHousing.lateral_offset_m", self.lateral_offset_m, allow_zero=True)
        _check_positive("HipHousing.radius_m", self.radius_m)
        _check_positive("HipHousing.width_m", self.width_m)


@dataclass(frozen=True, slots=True)
class JointSpec:
    """Range of motion and actuator of one joint kind (per leg).

    lower_rad/upper_rad: range of motion [rad]; max_torque_nm: motor torque limit [N m];
    max_speed_rad_s: motor speed limit [rad/s].
    """

    lower_rad: float
    upper_rad: float
    max_torque_nm: float
    max_speed_rad_s: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lower_rad) and math.isfinite(self.upper_rad)):
            raise PatientError("JointSpec.lower_rad/upper_rad", (self.lower_rad, self.upper_rad),
                               "finite angles [rad]")
        if not self.lower_rad < 0.0 < self.upper_rad:
            raise PatientError("JointSpec.lower_rad/upper_rad", (self.lower_rad, self.upper_rad),
                               "lower < 0 < upper (standing, all joints at 0, inside the range)")
        _check_positive("JointSpec.max_torque_nm", self.max_torque_nm)
        _check_positive("JointSpec.max_speed_rad_s", self.max_speed_rad_s)


def _deg(lower_deg: float, upper_deg: float, torque_nm: float, speed_rad_s: float) -> JointSpec:
    return JointSpec(math.radians(lower_deg), math.radians(upper_deg), torque_nm, speed_rad_s)


def _default_joints() -> dict[str, JointSpec]:
    return {
        "ankle_pitch": _deg(-40.0, 30.0, 150.0, 4.0),
        "ankle_roll": _deg(-25.0, 25.0, 150.0, 4.0),
        "knee_pitch": _deg(-120.0, 5.0, 200.0, 5.0),
        "hip_pitch": _deg(-30.0, 135.0, 200.0, 5.0),
        "hip_roll": _deg(-30.0, 30.0, 200.0, 4.0),
    }


@dataclass(frozen=True, slots=True)
class Exoskeleton:
    """A stationary lower-limb exoskeleton with its feet bound to footplates ([0012]-[0019]).

    The frame segments are per leg (``foot`` is the footplate and shoe binding, rigid with the
    ground-bound foot), except ``pelvis``: the single hip frame and back support, rigid with the
    trunk, which includes the two ``hip_housing`` (the URDFs place those between the hip
    joints). ``joint_damping_nms_rad`` is the viscous friction of each leg joint [N m s/rad]; the
    sagittal model pairs the legs, so its joints have twice that, the patent's beta = 5 N m s/rad
    ([0062]) by default. ``motor_time_constant_s`` is the first-order motor lag [s].
    """

    foot: FrameSegment = FrameSegment(1.0)
    shank: FrameSegment = FrameSegment(2.0)
    thigh: FrameSegment = FrameSegment(3.0)
    pelvis: FrameSegment = FrameSegment(6.0, com_fraction=0.2)
    footplate: Footplate = Footplate()
    joints: dict[str, JointSpec] = field(default_factory=_default_joints)
    joint_damping_nms_rad: float = 2.5
    motor_time_constant_s: float = 0.01
    hip_housing: HipHousing = HipHousing()

    def __post_init__(self) -> None:
        missing = sorted(set(JOINT_KINDS) - set(self.joints))
        unknown = sorted(set(self.joints) - set(JOINT_KINDS))
        if missing or unknown:
            raise PatientError("Exoskeleton.joints", sorted(self.joints),
                               f"exactly the joint kinds {', '.join(JOINT_KINDS)}")
        _check_positive("Exoskeleton.joint_damping_nms_rad", self.joint_damping_nms_rad,
                        allow_zero=True)
        _check_positive("Exoskeleton.motor_time_constant_s", self.motor_time_constant_s)
        # A frozen view: the mapping cannot be changed through the instance.
        object.__setattr__(self, "joints", _FrozenJoints(self.joints))

    def joint(self, kind: str) -> JointSpec:
        """The spec of a joint kind (``ankle_pitch``, ...) or of a URDF joint name."""
        for prefix in ("right_", "left_"):
            kind = kind.removeprefix(prefix)
        try:
            return self.joints[kind]
        except KeyError:
            raise PatientError("joint", kind, f"one of {', '.join(JOINT_KINDS)}") from None

    @property
    def hip_housing_mass_kg(self) -> float:
        """Mass of one hip housing [kg], a share of the pelvis frame's."""
        return self.hip_housing.pelvis_mass_fraction * self.pelvis.mass_kg

    @property
    def total_mass_kg(self) -> float:
        """Mass of the whole device, both legs and the pelvis frame [kg]."""
        legs = self.foot.mass_kg + self.shank.mass_kg + self.thigh.mass_kg
        return 2.0 * legs + self.pelvis.mass_kg


class _FrozenJoints(dict):
    """A dict that refuses changes, so a frozen Exoskeleton stays frozen."""

    def _refuse(self, *args: object, **kwargs: object) -> None:
        raise TypeError("Exoskeleton.joints is read-only; build a new Exoskeleton instead")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _refuse  # type: ignore[assignment]

    def __hash__(self) -> int:  # type: ignore[override]
        return hash(tuple(sorted(self.items())))

    def __reduce__(self) -> tuple[type, tuple[dict[str, JointSpec]]]:
        # Rebuilt from a plain dict (dict's own reduction sets the items one by one, which
        # this class refuses): a pickled Exoskeleton, or a Plan that holds one, loads back.
        return (_FrozenJoints, (dict(self),))
