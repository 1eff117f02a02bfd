"""Loading a URDF into Pinocchio, checked: the ``Robot`` every later stage works on.

Pinocchio's ``centerOfMass`` leaves out the bodies welded to the universe (the feet bound to
the footplates); exotraj's COG is the WHOLE system's, fixed feet included, because the ground
reaction under the footplate carries them too: statically the ZMP is then exactly below this
COG ([0098]). ``Robot.com`` returns that whole-body COG; ``Robot.moving_com`` Pinocchio's.
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from exotraj.errors import ModelError

__all__ = ["MASS_TOLERANCE_KG", "Robot", "check_urdf", "load_robot", "motors_per_joint",
           "robot_from_xml"]

#: URDF masses are written with 10 significant digits: the sum matches to far better than this.
MASS_TOLERANCE_KG = 1e-6


@dataclass(frozen=True, slots=True)
class Robot:
    """A Pinocchio model with the facts exotraj needs about it.

    joint_names: the revolute joints in configuration order; lower_rad/upper_rad: ranges
    [rad]; max_torque_nm, max_speed_rad_s, damping_nms_rad per joint (max_torque_nm: the
    joint's, ``motors_per_joint`` times the URDF's per-motor ``<limit effort>``); fixed_mass_kg and
    fixed_com_m: the bodies welded to the ground [kg], [m]; total_mass_kg [kg].
    """

    name: str
    model: pin.Model
    urdf_path: Path | None
    joint_names: tuple[str, ...]
    lower_rad: np.ndarray
    upper_rad: np.ndarray
    max_torque_nm: np.ndarray
    max_speed_rad_s: np.ndarray
    damping_nms_rad: np.ndarray
    fixed_mass_kg: float
    fixed_com_m: np.ndarray
    total_mass_kg: float

    @property
    def nq(self) -> int:
        return self.model.nq

    def frame_id(self, name: str) -> int:
        if not self.model.existFrame(name):
            names = sorted(f.name for f in self.model.frames)
            raise ModelError(f"{self.name}: no frame {name!r}; frames are {', '.join(names)}")
        return self.model.getFrameId(name)

    def com(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """Whole-body COG [m] at joint angles ``q`` [rad], fixed feet included."""
        data = data or self.model.createData()
        moving = pin.centerOfMass(self.model, data, np.asarray(q, dtype=float))
        m_moving = self.total_mass_kg - self.fixed_mass_kg
        return (m_moving * moving + self.fixed_mass_kg * self.fixed_com_m) / self.total_mass_kg

    def com_jacobian(self, q: np.ndarray, data: pin.Data | None = None) -> np.ndarray:
        """d com / d q of the whole-body COG [m/rad], shape (3, nq)."""
        data = data or self.model.createData()
        jac = pin.jacobianCenterOfMass(self.model, data, np.asarray(q, dtype=float))
        return jac * (self.total_mass_kg - self.fixed_mass_kg) / self.total_mass_kg

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """Uniform joint angles inside the joint ranges [rad]."""
        return rng.uniform(self.lower_rad, self.upper_rad)


def _build_model(urdf: Path) -> pin.Model:
    try:
        return pin.buildModelFromUrdf(str(urdf))
    except (RuntimeError, ValueError) as err:
        raise ModelError(f"{urdf}: Pinocchio cannot load it: {err}") from err


def load_robot(urdf: str | Path, name: str | None = None) -> Robot:
    """Load a URDF file whose joints are all revolute (one DOF each) into a ``Robot``."""
    path = Path(urdf)
    if not path.is_file():
        raise ModelError(f"{path}: no such URDF file")
    return _robot(_build_model(path), name, path.resolve(), str(path))


def robot_from_xml(xml: str, name: str, source: str = "<generated URDF>") -> Robot:
    """A ``Robot`` from URDF text (no file): for models generated in memory."""
    try:
        model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as err:
        raise ModelError(f"{source}: Pinocchio cannot load it: {err}") from err
    return _robot(model, name, None, source)


def motors_per_joint(joint_name: str) -> int:
    """How many motors drive a URDF joint: one for a sided joint (``right_knee_pitch``), two
    for an unsided one (the paired sagittal model's ``knee_pitch`` turns both legs)."""
    return 1 if joint_name.startswith(("right_", "left_")) else 2


def _robot(model: pin.Model, name: str | None, path: Path | None, source: str) -> Robot:
    for i in range(1, model.njoints):
        if model.joints[i].nq != 1 or model.joints[i].nv != 1:
            raise ModelError(f"{source}: joint {model.names[i]!r} "
                             f"({model.joints[i].shortname()}) is not a 1-DOF revolute joint")
    fixed = model.inertias[0]
    return Robot(
        name=name or model.name,
        model=model,
        urdf_path=path,
        joint_names=tuple(model.names[1:]),
        lower_rad=np.array(model.lowerPositionLimit),
        upper_rad=np.array(model.upperPositionLimit),
        max_torque_nm=np.array(model.effortLimit)
        * np.array([motors_per_joint(n) for n in model.names[1:]], dtype=float),
        max_speed_rad_s=np.array(model.velocityLimit),
        damping_nms_rad=np.array(model.damping),
        fixed_mass_kg=float(fixed.mass),
        fixed_com_m=np.array(fixed.lever),
        total_mass_kg=float(sum(model.inertias[i].mass for i in range(model.njoints))),
    )


class _Collect(logging.Handler):
    def __init__(self) -> None:
        super().__init__(level=logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def check_urdf(urdf: Path, expected_mass_kg: float | None = None) -> None:
    """Load ``urdf`` with yourdfpy and Pinocchio; raise ``ModelError`` on any warning or error.

    Also checks that the total mass (including welded bodies) is ``expected_mass_kg``.
    """
    import yourdfpy

    handler = _Collect()
    logger = logging.getLogger("yourdfpy")
    logger.addHandler(handler)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                parsed = yourdfpy.URDF.load(str(urdf), load_meshes=False,
                                            build_scene_graph=True)
            except Exception as err:  # yourdfpy raises a variety of parser errors
                raise ModelError(f"{urdf}: yourdfpy cannot load it: {err}") from err
            valid = parsed.validate()
    finally:
        logger.removeHandler(handler)
    problems = handler.messages + [str(w.message) for w in caught]
    if not valid or problems:
        raise ModelError(f"{urdf}: yourdfpy reports: {'; '.join(problems) or 'invalid URDF'}")
    model = _build_model(urdf)
    total = sum(model.inertias[i].mass for i in range(model.njoints))
    if expected_mass_kg is not None and abs(total - expected_mass_kg) > MASS_TOLERANCE_KG:
        raise ModelError(f"{urdf}: total mass {total:.6f} kg, expected {expected_mass_kg:.6f} kg "
                         "(patient + exoskeleton)")
