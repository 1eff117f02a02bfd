"""The folder of ``exotraj design --plane frontal`` (Fig. 12) as the run-time loop reads it.

``read_frontal_design`` reads and validates controller.npz + controller.json (file, field,
value, expected in every error, as ``designed.read_design``); ``design_plane`` tells a frontal
folder from a sagittal one; ``linear_dc_foot_admittance`` is the independent DC check of the
design: the linear closed loop of the design's plant (M, D, K, velocity loop, motor lag,
muscle lag) and its continuous controller, C_o -> free-foot y, z at s = 0 (plant statics, not
the design's extended system).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exotraj.arrays import read_only
from exotraj.control.sagittal.designed import (
    SAMPLE_TIME_S,
    ControllerFileError,
    _files,
    _get,
    _matrix,
    _per_joint,
    _read_files,
    _read_json,
)
from exotraj.control.sagittal.scheduled import is_schedule_folder
from exotraj.design.frontal.system import FrontalPlant, balance_foot_map

__all__ = [
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "SCHEDULE_JOINT",
    "FrontalDesign",
    "design_plane",
    "linear_dc_foot_admittance",
    "read_frontal_design",
    "schedule_of",
]

#: The design joint whose angle schedules the designs of a folder: the free hip roll (it
#: sweeps ~0.3 rad from the lift-off to the lifted hold of weight_shift; the stance hip moves
#: with it, the ankle little).
SCHEDULE_JOINT = 2

#: The design's input channels (EMG of the two hips, three roll errors and rates) and outputs.
INPUT_NAMES = tuple(
    [f"y_o_{i}" for i in range(2)]
    + [f"theta_error_{i}" for i in range(3)]
    + [f"theta_dot_meas_{i}" for i in range(3)]
)
OUTPUT_NAMES = ("u_0", "u_1")
#: Scheduled designs closer than this in their free hip roll [rad] would blend as one.
MIN_NODE_GAP_RAD = 0.02


def design_plane(path: Path | str) -> str:
    """ "frontal" or "sagittal": the plane of the design in ``path`` (its controller.json's
    ``plane``; sagittal designs do not write one; a posture schedule's folder, with
    ``schedule.json``, is sagittal). Missing files raise ``ControllerFileError``."""
    if is_schedule_folder(Path(path)):
        return "sagittal"
    return str(_read_json(_files(Path(path))[1]).get("plane", "sagittal"))


@dataclass(frozen=True, slots=True)
class FrontalDesign:
    """A validated frontal design. A_d, B_d, C_d, D_d: the 1 kHz discrete controller
    u = K [y_o; theta - theta_ref; theta'] (u hip velocity commands [rad/s]); A, B, C, D the
    continuous one; plant: the design's single-stance model; velocity_gain_nms_rad K_v,
    stiffness_nm_rad k_o, viscosity_nms_rad beta_o per hip; muscle_time_constant_s [s];
    dc_foot_admittance_m_per_nm: the design's C_o -> foot y, z at DC [m/(N m)] (2, 2);
    scheduled: the designs at the other postures of the folder's schedule (``schedule_of``)."""

    A_d: np.ndarray
    B_d: np.ndarray
    C_d: np.ndarray
    D_d: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    sample_time_s: float
    plant: FrontalPlant
    velocity_gain_nms_rad: np.ndarray
    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    muscle_time_constant_s: float
    dc_foot_admittance_m_per_nm: np.ndarray
    hinf_norm: float
    source: str
    scheduled: tuple[FrontalDesign, ...] = ()

    def __post_init__(self) -> None:
        for name in (
            "A_d",
            "B_d",
            "C_d",
            "D_d",
            "A",
            "B",
            "C",
            "D",
            "velocity_gain_nms_rad",
            "stiffness_nm_rad",
            "viscosity_nms_rad",
            "dc_foot_admittance_m_per_nm",
        ):
            object.__setattr__(self, name, read_only(getattr(self, name)))
        object.__setattr__(self, "scheduled", tuple(self.scheduled))

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.plant.joint_names

    @property
    def schedule_angle_rad(self) -> float:
        """The design posture's free hip roll [rad]: its node in the schedule."""
        return float(self.plant.posture_rad[SCHEDULE_JOINT])

    @property
    def foot_map(self) -> np.ndarray:
        """J_bal (2, 2) [m/rad]: hip deflections -> foot y, z with the ankle balanced."""
        return balance_foot_map(self.plant)


def read_frontal_design(
    path: Path | str,
    joint_names: tuple[str, ...] | None = None,
    held_joint_names: tuple[str, ...] | None = None,
    sample_time_s: float = SAMPLE_TIME_S,
) -> FrontalDesign:
    """Read and validate the frontal design in ``path`` (folder or one of its controller files)
    for a model whose roll joints are ``joint_names`` (stance ankle, stance hip, free hip) and
    whose held joints are ``held_joint_names`` (None: checked by ``DesignedFrontal.attach``
    against the simulated model), run every ``sample_time_s`` [s]. Every problem raises
    ``ControllerFileError`` (file, field, value, expected)."""
    npz_path, json_path, data, doc = _read_files(Path(path))
    plane = doc.get("plane", "sagittal")
    if plane != "frontal":
        raise ControllerFileError(
            json_path, "plane", plane, '"frontal" (`exotraj design --plane frontal`)'
        )
    plant_doc = _get(doc, "plant", json_path)
    names = tuple(_get(plant_doc, "joint_names", json_path, "plant."))
    if joint_names is not None and names != tuple(joint_names):
        raise ControllerFileError(
            json_path,
            "plant.joint_names",
            list(names),
            f"the simulated model's roll joints {list(joint_names)} (the same stance side)",
        )
    held = tuple(_get(plant_doc, "held_joint_names", json_path, "plant."))
    if held_joint_names is not None and held != tuple(held_joint_names):
        raise ControllerFileError(
            json_path,
            "plant.held_joint_names",
            list(held),
            f"the simulated model's other joints {list(held_joint_names)}",
        )
    actuated = list(_get(plant_doc, "actuated", json_path, "plant."))
    if actuated != [1, 2]:
        raise ControllerFileError(
            json_path, "plant.actuated", actuated, "[1, 2] (the two hips; the ankle passive)"
        )
    dt = float(np.asarray(_get(data, "sample_time_s", npz_path)))
    if abs(dt - sample_time_s) > 1e-12:
        raise ControllerFileError(
            npz_path,
            "sample_time_s",
            dt,
            f"{sample_time_s} s (the control period of the simulator)",
        )
    for key, expected in (("input_names", INPUT_NAMES), ("output_names", OUTPUT_NAMES)):
        got = [str(s) for s in np.atleast_1d(_get(data, key, npz_path))]
        if got != list(expected):
            raise ControllerFileError(npz_path, key, got, f"{list(expected)}")
    mats = {}
    for suffix in ("_d", ""):
        a = np.asarray(_get(data, f"A{suffix}", npz_path))
        ns = a.shape[0] if a.ndim == 2 else 0
        shapes = {"A": (ns, ns), "B": (ns, 8), "C": (2, ns), "D": (2, 8)}
        for key, shape in shapes.items():
            name = f"{key}{suffix}"
            mats[name] = _matrix(_get(data, name, npz_path), npz_path, name, shape)
    n = 3
    plant = FrontalPlant(
        joint_names=names,
        posture_rad=_per_joint(
            _get(data, "plant_posture_rad", npz_path),
            npz_path,
            "plant_posture_rad",
            n,
            positive=False,
        ),
        mass_matrix=_matrix(
            _get(data, "plant_mass_matrix", npz_path), npz_path, "plant_mass_matrix", (n, n)
        ),
        damping=_matrix(_get(data, "plant_damping", npz_path), npz_path, "plant_damping", (n, n)),
        gravity_stiffness=_matrix(
            _get(data, "plant_gravity_stiffness", npz_path),
            npz_path,
            "plant_gravity_stiffness",
            (n, n),
        ),
        motor_time_constant_s=float(_get(plant_doc, "motor_time_constant_s", json_path, "plant.")),
        foot_jacobian_m_rad=_matrix(
            _get(data, "plant_foot_jacobian_m_rad", npz_path),
            npz_path,
            "plant_foot_jacobian_m_rad",
            (2, n),
        ),
        actuated=(1, 2),
        gravity_torque_nm=_per_joint(
            _get(data, "plant_gravity_torque_nm", npz_path),
            npz_path,
            "plant_gravity_torque_nm",
            n,
            positive=False,
        ),
        held_joint_names=held,
        held_posture_rad=np.asarray(
            _get(plant_doc, "held_posture_rad", json_path, "plant."), dtype=float
        ),
    )
    req = _get(doc, "requirements", json_path)

    def hips(key: str) -> np.ndarray:
        return _per_joint(
            _get(req, key, json_path, "requirements."),
            json_path,
            f"requirements.{key}",
            2,
            positive=True,
        )

    tau_musc = float(_get(req, "muscle_time_constant_s", json_path, "requirements."))
    if not (math.isfinite(tau_musc) and tau_musc > 0):
        raise ControllerFileError(
            json_path, "requirements.muscle_time_constant_s", tau_musc, "a time constant > 0 [s]"
        )
    dc = _matrix(
        _get(doc, "dc_foot_admittance_m_per_nm", json_path),
        json_path,
        "dc_foot_admittance_m_per_nm",
        (2, 2),
    )
    scheduled = []
    for k, sub in enumerate(doc.get("schedule", [])):
        if not isinstance(sub, str) or _sub_doc(npz_path.parent / sub).get("schedule"):
            raise ControllerFileError(
                json_path, f"schedule[{k}]", sub, "a subfolder holding one design (no schedule)"
            )
        scheduled.append(read_frontal_design(npz_path.parent / sub, names, held, sample_time_s))
    nodes = [float(_get(data, "plant_posture_rad", npz_path)[SCHEDULE_JOINT])]
    nodes += [d.schedule_angle_rad for d in scheduled]
    if min(np.diff(np.sort(nodes)), default=1.0) < MIN_NODE_GAP_RAD:
        raise ControllerFileError(
            json_path,
            "schedule",
            doc.get("schedule"),
            f"designs whose free hip roll postures differ by >= {MIN_NODE_GAP_RAD} rad",
        )
    return FrontalDesign(
        **mats,
        sample_time_s=dt,
        plant=plant,
        velocity_gain_nms_rad=hips("velocity_gain_nms_rad"),
        stiffness_nm_rad=hips("stiffness_nm_rad"),
        viscosity_nms_rad=hips("viscosity_nms_rad"),
        muscle_time_constant_s=tau_musc,
        dc_foot_admittance_m_per_nm=dc,
        hinf_norm=float(doc.get("hinf_norm", np.nan)),
        source=str(npz_path.parent),
        scheduled=tuple(scheduled),
    )


def _sub_doc(folder: Path) -> dict:
    """The controller.json of a scheduled design's ``folder``."""
    return _read_json(_files(folder)[1])


def schedule_of(design: FrontalDesign) -> tuple[tuple[FrontalDesign, ...], list[float]]:
    """(designs, nodes): ``design`` and its scheduled ones, sorted by their nodes (the free hip
    roll of their postures [rad], strictly increasing)."""
    designs = sorted((design, *design.scheduled), key=lambda d: d.schedule_angle_rad)
    return tuple(designs), [d.schedule_angle_rad for d in designs]


def linear_dc_foot_admittance(design: FrontalDesign) -> np.ndarray:
    """C_o -> free-foot (y, z) at DC [m/(N m)] of the linear closed loop (module docstring).

    Plant states (theta, theta', tau_m, c_p), controller states x_k; at DC the muscle's c_p =
    C_o, the EMG y_o = C_o, the velocities are zero and tau_m = K_v u, so the static balance
    K theta = S (K_v u + C_o), u = C_c (-A_c)^-1 B_c y + D_c y with y = [C_o, theta, 0]: a
    linear system in theta for each unit C_o."""
    p = design.plant
    sel = p.selection
    k_v = np.diag(design.velocity_gain_nms_rad)
    a_c, b_c, c_c, d_c = design.A, design.B, design.C, design.D
    dc_ctrl = d_c - c_c @ np.linalg.solve(a_c, b_c)  # (2, 8)
    g_emg, g_theta = dc_ctrl[:, :2], dc_ctrl[:, 2:5]
    # K theta = S K_v (g_theta theta + g_emg C_o) + S C_o
    lhs = p.gravity_stiffness - sel @ k_v @ g_theta
    theta = np.linalg.solve(lhs, sel @ (k_v @ g_emg + np.eye(2)))
    return p.foot_jacobian_m_rad @ theta
