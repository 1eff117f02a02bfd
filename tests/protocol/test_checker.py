"""The one checker of protocol and device tables: a key's `Bounds` are checked by
`Checker.checked_table` with the same wording in both kinds of file."""

from __future__ import annotations

import pytest

from exotraj.model.exoskeleton import Exoskeleton
from exotraj.protocol.checker import Checker
from exotraj.protocol.device_schema import (
    DEVICE_TOP_KEYS,
    FOOTPLATE_KEYS,
    FRAME_KEYS,
    HIP_HOUSING_KEYS,
    JOINT_KEYS,
    TORQUE_RANGE_NM,
)
from exotraj.protocol.rules import PLANES
from exotraj.protocol.schema import COMPLIANCE_KEYS, PATIENT_KEYS, Bounds, Key

KEYS = (Key("torque_nm", "number", "a torque [N m]", required_in=PLANES,
            bounds=Bounds.of((0.0, 10.0), "N m", positive=True, detail="why")),
        Key("label", "string", "a label"))


def _check(table: dict[str, object]) -> tuple[dict[str, object], list[str]]:
    checker = Checker("f.toml", Exoskeleton())
    typed = checker.checked_table("t", table, KEYS, "the test table")
    return typed, checker.messages


def test_a_valid_number_becomes_a_float_and_keeps_its_value() -> None:
    typed, messages = _check({"torque_nm": 4, "label": "x"})
    assert messages == []
    assert typed == {"torque_nm": 4.0, "label": "x"}
    assert isinstance(typed["torque_nm"], float)


@pytest.mark.parametrize(("table", "message"), [
    ({"torque_nm": 0}, "f.toml: t.torque_nm = 0 is not allowed: expected a number > 0 [N m]"),
    ({"torque_nm": 12.5}, "f.toml: t.torque_nm = 12.5 is outside the allowed range 0..10 N m "
                          "(why)"),
    ({"torque_nm": float("nan")}, "f.toml: t.torque_nm = nan is not allowed: expected a finite "
                                  "number [N m]"),
    ({"torque_nm": "4"}, 'f.toml: t.torque_nm = "4" has the wrong type: expected a number, '
                         "got a string"),
    ({"torque_nm": 4, "torque": 1}, "f.toml: t.torque = 1 is not a key of the test table (did "
                                    'you mean "torque_nm"?); allowed: torque_nm, label'),
    ({}, "f.toml: t.torque_nm is missing: a torque [N m]"),
])
def test_each_problem_is_one_line_naming_file_key_and_allowed(table: dict[str, object],
                                                              message: str) -> None:
    typed, messages = _check(table)
    assert messages == [message]
    assert "torque_nm" not in typed or typed["torque_nm"] == 4.0  # an invalid number is dropped


def test_every_device_number_has_bounds() -> None:
    """A device number without bounds would pass unchecked (a unit slip unseen)."""
    for keys in (DEVICE_TOP_KEYS, FOOTPLATE_KEYS, FRAME_KEYS, JOINT_KEYS, HIP_HOUSING_KEYS):
        for key in keys:
            assert (key.kind == "number") == (key.bounds is not None), key.name
    torque = next(key for key in JOINT_KEYS if key.name == "max_torque_nm")
    assert torque.bounds == Bounds(TORQUE_RANGE_NM[0], TORQUE_RANGE_NM[1], "N m", positive=True)


def test_protocol_numbers_with_a_fixed_range_have_bounds() -> None:
    for key in COMPLIANCE_KEYS + PATIENT_KEYS:
        assert (key.kind == "number") == (key.bounds is not None), key.name


def test_bounds_on_a_key_that_is_not_a_number_is_refused() -> None:
    with pytest.raises(ValueError, match="bounds are for numbers"):
        Key("name", "string", "a name", bounds=Bounds())
