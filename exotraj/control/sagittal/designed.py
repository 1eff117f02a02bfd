"""The robust controller of ``exotraj design`` as the simulator's primary law.

``exotraj design`` writes ``controller.npz`` + ``controller.json``: a 2-DOF controller
u = K(s) [y_o; theta - theta_ref; theta'] designed on the joint-space linearization of the
patient in the device about ``plant_posture_rad`` (standing), discretised at 1 kHz (Tustin).
The simulator (``exotraj.control.sagittal.primary``) runs a ``DiscreteController`` with inputs
w = [y_o, theta_ref - theta, theta'_ref - theta'] and outputs [u_m, theta_o].
``read_design`` reads and validates the two files; ``adapt_design`` turns what it read into
that interface; ``load_designed_controller`` does both. ``read_design(..., stem=
"controller_inhibited")`` reads the inhibited design written beside them
(``exotraj.control.sagittal.inhibited_pair``).

How the design's signals are read in the nonlinear loop (documented choices):

- Inputs. The design's measurement is theta_error = theta - theta_ref (its reference range is
  0: the reference is the linearization posture, whose gravity the reference feedforward
  supplies) and theta_dot_meas = theta' (a zero reference velocity). In the moving exercise the
  reference's own motion is the feedforward's (``ReferenceFeedforward``), so the design's
  velocity input is read as the velocity error theta' - theta'_ref. Both error columns of the
  design's B and D are therefore negated: [y_o, -(theta_ref - theta), -(theta'_ref - theta')].
- theta_o. The design's purpose is that the achieved admittance C_o -> theta follows the
  desired visco-elastic reaction beta_o theta_o' + k_o theta_o = C_o ([0044], [0049]-[0050]);
  the design itself has no theta_o output. The adapter adds one: diag(1 / (k_o + beta_o s))
  applied to y_o, zero-order hold at the sample time, one state per joint, the k_o, beta_o the
  design was made for (``controller.json`` ``requirements``). The postural loop and the
  inhibitor use it as the offset the patient is allowed. Where the achieved admittance differs
  from the desired one (``dc_admittance_rad_per_nm`` in the json: about -3 dB at DC for the
  default design) the postural loop's model of the deflection is off by that much.
- Gravity at the offset. The simulator adds the inverse dynamics at the commanded posture
  theta_ref + delta + theta_o. The design's u already holds the deflection against gravity
  (its plant M theta'' + D theta' + K theta = u + c_p has the gravity stiffness K in it), so
  the feedforward's K theta_o would be counted twice. The adapter subtracts it: u_m = u -
  K theta_o, with K the design's ``plant_gravity_stiffness`` (exact to first order about the
  design posture). ``feedforward_offset_correction=False`` keeps the raw u.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from exotraj.arrays import read_only
from exotraj.control.sagittal.primary import DiscreteController
from exotraj.errors import DesignError

__all__ = [
    "CONTROLLER_FILES",
    "INHIBITED_FILES",
    "SAMPLE_TIME_S",
    "ControllerFileError",
    "DesignedController",
    "adapt_design",
    "desired_admittance_filter",
    "load_designed_controller",
    "read_design",
]

#: The two files ``exotraj design`` writes in its output folder.
CONTROLLER_FILES = ("controller.npz", "controller.json")
#: The inhibited ([0117], stiff admittance) design it writes beside them.
INHIBITED_FILES = ("controller_inhibited.npz", "controller_inhibited.json")
#: The simulator's control period [s] (1 kHz), which the design must have been discretised at.
SAMPLE_TIME_S = 1e-3
#: The sagittal model's joints, in its order.
SAGITTAL_JOINT_NAMES = ("ankle_pitch", "knee_pitch", "hip_pitch")
#: npz and json hold the same matrices as binary and as decimal text: they agree to this.
_JSON_NPZ_RTOL = 1e-9


class ControllerFileError(DesignError, ValueError):
    """A controller file of ``exotraj design`` is missing, malformed or does not fit."""

    def __init__(self, path: Path | str, field: str, value: object, expected: str) -> None:
        self.path, self.field, self.value, self.expected = str(path), field, value, expected
        shown = value if len(repr(value)) < 200 else f"{repr(value)[:200]}..."
        super().__init__(f"{path}: {field} = {shown!r}: expected {expected}")


@dataclass(frozen=True, slots=True)
class DesignedController:
    """What ``read_design`` found in the files, validated.

    A_d, B_d, C_d, D_d: the discrete design u = K [y_o; theta - theta_ref; theta'];
    sample_time_s [s]; joint_names (URDF); stiffness_nm_rad k_o [N m/rad] and
    viscosity_nms_rad beta_o [N m s/rad] it was designed for; gravity_stiffness_nm_rad K
    [N m/rad] and posture_rad [rad] of its linearization; dc_admittance_rad_per_nm: the
    design's achieved C_o -> theta at DC [rad/(N m)]; form, hinf_norm: as in the json;
    source: the folder read.
    """

    A_d: np.ndarray
    B_d: np.ndarray
    C_d: np.ndarray
    D_d: np.ndarray
    sample_time_s: float
    joint_names: tuple[str, ...]
    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    gravity_stiffness_nm_rad: np.ndarray
    posture_rad: np.ndarray
    dc_admittance_rad_per_nm: np.ndarray
    form: str
    hinf_norm: float
    source: str

    def __post_init__(self) -> None:
        for name in (
            "A_d",
            "B_d",
            "C_d",
            "D_d",
            "stiffness_nm_rad",
            "viscosity_nms_rad",
            "gravity_stiffness_nm_rad",
            "posture_rad",
            "dc_admittance_rad_per_nm",
        ):
            object.__setattr__(self, name, read_only(getattr(self, name)))

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def n_states(self) -> int:
        return int(self.A_d.shape[0])


def _files(path: Path, stem: str = "controller") -> tuple[Path, Path]:
    if not path.exists():
        raise ControllerFileError(
            path, "path", "missing", "the --out folder of `exotraj design` (or a file in it)"
        )
    folder = path if path.is_dir() else path.parent
    if not path.is_dir() and path.name not in CONTROLLER_FILES + INHIBITED_FILES:
        raise ControllerFileError(
            path, "file name", path.name, f"a design folder or one of {', '.join(CONTROLLER_FILES)}"
        )
    npz, doc = folder / f"{stem}.npz", folder / f"{stem}.json"
    for file in (npz, doc):
        if not file.is_file():
            raise ControllerFileError(
                file,
                "file",
                "missing",
                f"the {stem}.npz and {stem}.json that `exotraj design --out DIR` writes",
            )
    return npz, doc


def _read_json(json_path: Path) -> dict:
    """The JSON object in ``json_path`` (``ControllerFileError`` if unreadable or not one)."""
    try:
        doc = json.loads(json_path.read_text())
    except (OSError, ValueError) as err:
        raise ControllerFileError(json_path, "file", "unreadable", "a JSON object") from err
    if not isinstance(doc, dict):
        raise ControllerFileError(json_path, "file", type(doc).__name__, "a JSON object")
    return doc


def _read_files(path: Path, stem: str = "controller") -> tuple[Path, Path, dict, dict]:
    """(npz path, json path, the npz arrays, the json object) of the design ``stem`` in
    ``path``; every problem is a ``ControllerFileError`` naming the file."""
    npz_path, json_path = _files(path, stem)
    try:
        with np.load(npz_path, allow_pickle=False) as archive:
            data = {key: archive[key] for key in archive.files}
    except (OSError, ValueError) as err:
        raise ControllerFileError(npz_path, "file", "unreadable", "a NumPy .npz archive") from err
    return npz_path, json_path, data, _read_json(json_path)


def _get(source: Any, key: str, where: Path, prefix: str = "") -> Any:
    if not isinstance(source, dict) or key not in source:
        raise ControllerFileError(
            where, f"{prefix}{key}", "missing", "a field written by `exotraj design` (re-run it)"
        )
    return source[key]


def _matrix(value: object, where: Path, field: str, shape: tuple[int, int]) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ControllerFileError(where, field, value, f"a numeric {shape} array") from err
    if arr.shape != shape:
        raise ControllerFileError(where, f"{field}.shape", arr.shape, f"{shape}")
    if not np.all(np.isfinite(arr)):
        raise ControllerFileError(where, field, "non-finite entries", "finite values")
    return arr


def _per_joint(value: object, where: Path, field: str, n: int, positive: bool) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise ControllerFileError(where, field, value, f"{n} numbers") from err
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or (positive and np.any(arr <= 0)):
        raise ControllerFileError(
            where, field, value, f"{n} finite values{' > 0' if positive else ''}"
        )
    return arr


def read_design(
    path: Path | str,
    joint_names: tuple[str, ...] = SAGITTAL_JOINT_NAMES,
    sample_time_s: float = SAMPLE_TIME_S,
    stem: str = "controller",
) -> DesignedController:
    """Read and validate the design in ``path`` (the ``--out`` folder of ``exotraj design`` or
    either of its two controller files) for a model with ``joint_names`` run every
    ``sample_time_s`` [s]; ``stem="controller_inhibited"`` reads the inhibited design beside
    it. Every problem raises ``ControllerFileError`` naming the file, the field, the value and
    what was expected."""
    npz_path, json_path, data, doc = _read_files(Path(path), stem)

    plant = _get(doc, "plant", json_path)
    names = tuple(_get(plant, "joint_names", json_path, "plant."))
    if names != tuple(joint_names):
        raise ControllerFileError(
            json_path,
            "plant.joint_names",
            list(names),
            f"the simulated model's joints {list(joint_names)}",
        )
    n = len(names)
    dt = float(np.asarray(_get(data, "sample_time_s", npz_path)))
    if abs(dt - sample_time_s) > 1e-12:
        raise ControllerFileError(
            npz_path,
            "sample_time_s",
            dt,
            f"{sample_time_s} s (the control period of the simulator)",
        )
    expected_in = [f"{g}_{i}" for g in ("y_o", "theta_error", "theta_dot_meas") for i in range(n)]
    expected_out = [f"u_{i}" for i in range(n)]
    for key, expected in (("input_names", expected_in), ("output_names", expected_out)):
        got = [str(s) for s in np.atleast_1d(_get(data, key, npz_path))]
        if got != expected:
            raise ControllerFileError(npz_path, key, got, f"{expected}")
    a_d = np.asarray(_get(data, "A_d", npz_path))
    ns = a_d.shape[0] if a_d.ndim == 2 else 0
    mats = {
        "A_d": _matrix(a_d, npz_path, "A_d", (ns, ns)),
        "B_d": _matrix(_get(data, "B_d", npz_path), npz_path, "B_d", (ns, 3 * n)),
        "C_d": _matrix(_get(data, "C_d", npz_path), npz_path, "C_d", (n, ns)),
        "D_d": _matrix(_get(data, "D_d", npz_path), npz_path, "D_d", (n, 3 * n)),
    }
    for key, arr in mats.items():
        text = _matrix(_get(doc, key, json_path), json_path, key, arr.shape)
        if not np.allclose(text, arr, rtol=_JSON_NPZ_RTOL, atol=0.0):
            raise ControllerFileError(
                json_path,
                key,
                "differs from controller.npz",
                "the same matrix in both files (one design per folder)",
            )
    gravity = _matrix(
        _get(data, "plant_gravity_stiffness", npz_path), npz_path, "plant_gravity_stiffness", (n, n)
    )
    posture = _per_joint(
        _get(data, "plant_posture_rad", npz_path), npz_path, "plant_posture_rad", n, positive=False
    )
    req = _get(doc, "requirements", json_path)
    k_o = _per_joint(
        _get(req, "stiffness_nm_rad", json_path, "requirements."),
        json_path,
        "requirements.stiffness_nm_rad",
        n,
        positive=True,
    )
    beta_o = _per_joint(
        _get(req, "viscosity_nms_rad", json_path, "requirements."),
        json_path,
        "requirements.viscosity_nms_rad",
        n,
        positive=True,
    )
    dc = _per_joint(
        _get(doc, "dc_admittance_rad_per_nm", json_path),
        json_path,
        "dc_admittance_rad_per_nm",
        n,
        positive=False,
    )
    return DesignedController(
        **mats,
        sample_time_s=dt,
        joint_names=names,
        stiffness_nm_rad=k_o,
        viscosity_nms_rad=beta_o,
        gravity_stiffness_nm_rad=gravity,
        posture_rad=posture,
        dc_admittance_rad_per_nm=dc,
        form=str(doc.get("form", "admittance")),
        hinf_norm=float(doc.get("hinf_norm", np.nan)),
        source=str(npz_path.parent),
    )


def desired_admittance_filter(
    stiffness_nm_rad: np.ndarray, viscosity_nms_rad: np.ndarray, dt_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """(a, b) per joint of the zero-order hold of theta_o = y_o / (k_o + beta_o s):
    theta_o[k+1] = a theta_o[k] + b y_o[k], a = exp(-k_o dt / beta_o), b = (1 - a) / k_o."""
    a = np.exp(-np.asarray(stiffness_nm_rad) * dt_s / np.asarray(viscosity_nms_rad))
    return a, (1.0 - a) / np.asarray(stiffness_nm_rad)


def adapt_design(
    design: DesignedController, feedforward_offset_correction: bool = True
) -> DiscreteController:
    """The design in the simulator's interface (module docstring): inputs [y_o, theta_ref -
    theta, theta'_ref - theta'], outputs [u_m, theta_o]; its states are the design's, then
    one theta_o per joint."""
    n, ns = design.n_joints, design.n_states
    eye, zero = np.eye(n), np.zeros((n, n))
    flip = np.diag(np.concatenate([np.ones(n), -np.ones(2 * n)]))
    a_o, b_o = desired_admittance_filter(
        design.stiffness_nm_rad, design.viscosity_nms_rad, design.sample_time_s
    )
    correction = -design.gravity_stiffness_nm_rad if feedforward_offset_correction else zero
    a = np.block([[design.A_d, np.zeros((ns, n))], [np.zeros((n, ns)), np.diag(a_o)]])
    b = np.vstack([design.B_d @ flip, np.hstack([np.diag(b_o), zero, zero])])
    c = np.block([[design.C_d, correction], [np.zeros((n, ns)), eye]])
    d = np.vstack([design.D_d @ flip, np.zeros((n, 3 * n))])
    j = design.joint_names
    inputs = (
        tuple(f"{x}_emg_nm" for x in j)
        + tuple(f"{x}_error_rad" for x in j)
        + tuple(f"{x}_error_rad_s" for x in j)
    )
    outputs = tuple(f"{x}_motor_cmd_nm" for x in j) + tuple(f"{x}_offset_rad" for x in j)
    return DiscreteController(a, b, c, d, design.sample_time_s, inputs, outputs)


def load_designed_controller(
    path: Path | str,
    joint_names: tuple[str, ...] = SAGITTAL_JOINT_NAMES,
    dt_s: float = SAMPLE_TIME_S,
    feedforward_offset_correction: bool = True,
) -> DiscreteController:
    """The controller ``exotraj design`` wrote in ``path`` (folder or file), validated for a
    model with ``joint_names`` at ``dt_s`` [s], as the simulator's primary law."""
    return adapt_design(read_design(path, joint_names, dt_s), feedforward_offset_correction)
