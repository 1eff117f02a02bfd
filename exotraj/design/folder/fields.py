"""The fields of a design's two files, as one table per plane, read by one loop.

A ``Field`` names its key (dotted in the JSON: ``requirements.stiffness_nm_rad``), the file
that holds it (``npz``, ``json``, or ``both``: the same matrix as binary and as decimal text,
which must agree), its shape in symbols (``n`` joints, ``ns`` states, ``m`` inputs, ``p``
outputs; a symbol not yet known is bound by the first field that has it) and its rule
(``finite`` numbers, ``positive`` ones, ``text`` a list of names). ``read_fields`` reads a
table in its order; a required value (``Require``: the sample time, the channel names, the
joints) is compared as it is read. Every problem is a ``ControllerFileError`` naming the file,
the key, the value and what was expected.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from exotraj.design.folder.files import ControllerFileError, DesignFiles, get

__all__ = ["FRONTAL_FIELDS", "SAGITTAL_FIELDS", "Field", "Require", "read_fields"]

#: npz and json hold the same matrices as binary and as decimal text: they agree to this.
JSON_NPZ_RTOL = 1e-9
#: A required sample time [s] is met to this.
SAMPLE_TIME_ATOL_S = 1e-12


@dataclass(frozen=True, slots=True)
class Field:
    """One field of a design: ``key``, ``file`` ("npz", "json", "both"), ``shape`` (ints and
    symbols; () a number), ``rule`` ("finite", "positive", "text"), ``optional`` (missing:
    ``default``)."""

    key: str
    file: str
    shape: tuple[int | str, ...] = ()
    rule: str = "finite"
    optional: bool = False
    default: Any = float("nan")


@dataclass(frozen=True, slots=True)
class Require:
    """A value a field must have (``value``), and the words of the message (``expected``)."""

    value: Any
    expected: str


_CONTROLLER = (
    Field("sample_time_s", "npz"),
    Field("input_names", "npz", ("m",), "text"),
    Field("output_names", "npz", ("p",), "text"),
    Field("A_d", "both", ("ns", "ns")),
    Field("B_d", "both", ("ns", "m")),
    Field("C_d", "both", ("p", "ns")),
    Field("D_d", "both", ("p", "m")),
)

#: ``exotraj design`` (sagittal): the 1 kHz controller, its linearization, its compliance.
SAGITTAL_FIELDS = (
    Field("plant.joint_names", "json", ("n",), "text"),
    *_CONTROLLER,
    Field("plant_gravity_stiffness", "npz", ("n", "n")),
    Field("plant_posture_rad", "npz", ("n",)),
    Field("requirements.stiffness_nm_rad", "json", ("n",), "positive"),
    Field("requirements.viscosity_nms_rad", "json", ("n",), "positive"),
    Field("dc_admittance_rad_per_nm", "json", ("n",)),
    Field("hinf_norm", "json", optional=True),
)

#: ``exotraj design --plane frontal``: both controllers and the single-stance plant (three
#: roll joints, the two hips actuated, ``h`` held joints).
FRONTAL_FIELDS = (
    Field("plane", "json", (), "text", optional=True, default="sagittal"),
    Field("plant.joint_names", "json", ("n",), "text"),
    Field("plant.held_joint_names", "json", ("h",), "text"),
    Field("plant.actuated", "json", ("a",), "text"),
    *_CONTROLLER,
    Field("A", "both", ("nc", "nc")),
    Field("B", "both", ("nc", "m")),
    Field("C", "both", ("p", "nc")),
    Field("D", "both", ("p", "m")),
    Field("plant_posture_rad", "npz", ("n",)),
    Field("plant_mass_matrix", "npz", ("n", "n")),
    Field("plant_damping", "npz", ("n", "n")),
    Field("plant_gravity_stiffness", "npz", ("n", "n")),
    Field("plant_foot_jacobian_m_rad", "npz", (2, "n")),
    Field("plant_gravity_torque_nm", "npz", ("n",)),
    Field("plant.motor_time_constant_s", "json", (), "positive"),
    Field("plant.held_posture_rad", "json", ("h",)),
    Field("requirements.velocity_gain_nms_rad", "json", ("a",), "positive"),
    Field("requirements.stiffness_nm_rad", "json", ("a",), "positive"),
    Field("requirements.viscosity_nms_rad", "json", ("a",), "positive"),
    Field("requirements.muscle_time_constant_s", "json", (), "positive"),
    Field("dc_foot_admittance_m_per_nm", "json", (2, "a")),
    Field("hinf_norm", "json", optional=True),
)


def _expected_shape(field: Field, got: tuple[int, ...], dims: dict[str, int]) -> tuple:
    """The field's shape with its symbols resolved; unknown ones are bound from ``got``."""
    for i, s in enumerate(field.shape):
        if isinstance(s, str) and s not in dims:
            dims[s] = got[i] if len(got) == len(field.shape) else 0
    return tuple(dims[s] if isinstance(s, str) else s for s in field.shape)


def _expectation(field: Field, shape: tuple) -> str:
    positive = " > 0" if field.rule == "positive" else ""
    if not shape:
        return f"a finite number{positive}"
    if len(shape) == 1:
        return f"{shape[0]} finite values{positive}"
    return f"a finite {shape} array"


def _numbers(field: Field, value: Any, where, dims: dict[str, int]) -> np.ndarray | float:
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        shape = _expected_shape(field, (), dims)
        raise ControllerFileError(where, field.key, value, _expectation(field, shape)) from err
    shape = _expected_shape(field, arr.shape, dims)
    bad_sign = field.rule == "positive" and bool(np.any(arr <= 0))
    if len(shape) >= 2 and arr.shape != shape:
        raise ControllerFileError(where, f"{field.key}.shape", arr.shape, f"{shape}")
    if arr.shape != shape or not np.all(np.isfinite(arr)) or bad_sign:
        shown = "non-finite entries" if len(shape) >= 2 and arr.shape == shape else value
        raise ControllerFileError(where, field.key, shown, _expectation(field, shape))
    return float(arr) if not shape else arr


def _text(field: Field, value: Any, where, dims: dict[str, int]) -> Any:
    if not field.shape:
        return value
    got = [v.item() if isinstance(v, np.generic) else v for v in np.atleast_1d(value)]
    if not all(isinstance(v, (str, int)) and not isinstance(v, bool) for v in got):
        raise ControllerFileError(where, field.key, value, "a list of names (or indices)")
    got = [str(v) if isinstance(v, str) else v for v in got]
    _expected_shape(field, (len(got),), dims)
    return got


def _check(field: Field, value: Any, where, require: Require | None) -> None:
    if require is None:
        return
    if isinstance(require.value, float):
        ok = isinstance(value, float) and abs(value - require.value) <= SAMPLE_TIME_ATOL_S
    else:
        ok = value == require.value
    if not ok:
        raise ControllerFileError(where, field.key, value, require.expected)


def _read_one(field: Field, files: DesignFiles, dims: dict[str, int], require) -> Any:
    source, where = (files.data, files.npz) if field.file != "json" else (files.doc, files.json)
    if field.optional and field.key not in source:
        return field.default
    raw = get(source, field.key, where)
    read = _text if field.rule == "text" else _numbers
    value = read(field, raw, where, dims)
    _check(field, value, where, require)
    if field.file == "both":
        text = _numbers(field, get(files.doc, field.key, files.json), files.json, dims)
        if not np.allclose(text, value, rtol=JSON_NPZ_RTOL, atol=0.0):
            raise ControllerFileError(
                files.json,
                field.key,
                f"differs from {files.npz.name}",
                "the same matrix in both files (one design per folder)",
            )
    return value


def read_fields(
    table: tuple[Field, ...],
    files: DesignFiles,
    dims: Mapping[str, int] | None = None,
    require: Mapping[str, Require] | None = None,
) -> dict[str, Any]:
    """Every field of ``table`` in ``files``, checked in the table's order: arrays of the
    field's shape, floats, or lists of names; ``dims``: symbols known in advance, ``require``:
    values some fields must have."""
    known = dict(dims or {})
    checks = require or {}
    return {f.key: _read_one(f, files, known, checks.get(f.key)) for f in table}
