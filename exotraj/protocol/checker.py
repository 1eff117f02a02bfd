"""The generic half of checking a protocol or device file: typed tables, numbers in their
`Bounds`, choices, joint names.

`Checker` collects one `Problem` per problem found, each with the file, the key path, the value
and what is allowed; `exotraj.protocol.validate` walks a protocol file with it,
`exotraj.protocol.device` a device file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from exotraj.model.exoskeleton import Exoskeleton
from exotraj.protocol.problem import Problem
from exotraj.protocol.rules import PLANES
from exotraj.protocol.schema import (
    KINDS,
    Key,
    closest,
    did_you_mean,
    format_choices,
    format_range,
    kind_of,
    show,
)

__all__ = ["Checker", "has_kind", "join_key"]


def join_key(path: str, key: str) -> str:
    """``path.key``, or ``key`` at the top level."""
    return f"{path}.{key}" if path else key


def has_kind(value: Any, kind: str) -> bool:
    """True if the parsed ``value`` is of the schema ``kind`` (one of KINDS)."""
    if kind == "string":
        return isinstance(value, str)
    if kind == "boolean":
        return isinstance(value, bool)
    if kind == "number":
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind == "table":
        return isinstance(value, dict)
    return isinstance(value, list)  # "array of tables": the items are checked by the caller


@dataclass(slots=True)
class Checker:
    """Walks one parsed file, collecting one `Problem` per problem.

    plane, stance, joints: what the file has stated so far (None while unknown or invalid).
    """

    source: str
    exoskeleton: Exoskeleton
    problems: list[Problem] = field(default_factory=list)
    plane: str | None = None
    stance: str | None = None
    joints: tuple[str, ...] | None = None

    def add(self, key_path: str, text: str, value: Any = None, allowed: str = "") -> None:
        """Record the problem ``<source>: <key_path> <text>`` of ``value`` (``allowed``: what
        is allowed there, in words)."""
        self.problems.append(Problem(self.source, key_path, value, allowed, text))

    @property
    def messages(self) -> list[str]:
        """The problems so far, one line each."""
        return [problem.message for problem in self.problems]

    def typed_table(self, path: str, table: Mapping[str, Any], keys: tuple[Key, ...],
                    what: str) -> dict[str, Any]:
        """The entries of ``table`` that are known keys of the right type; report the rest."""
        by_name = {key.name: key for key in keys}
        accepted = [key.name for key in keys if self.plane is None or self.plane in key.planes]
        typed: dict[str, Any] = {}
        for name, value in table.items():
            key = by_name.get(name)
            if key is None or name not in accepted:
                match = closest(name, accepted)
                hints = ([f'it is for plane = "{key.planes[0]}"'] if key is not None else []) + (
                    [f'did you mean "{match}"?'] if match else [])
                hint = f" ({'; '.join(hints)})" if hints else ""
                self.add(join_key(path, name), f"= {show(value)} is not a key of {what}{hint}; "
                         f"allowed: {', '.join(accepted)}", value, ", ".join(accepted))
            elif not has_kind(value, key.kind):
                self.add(join_key(path, name), f"= {show(value)} has the wrong type: expected "
                         f"{KINDS[key.kind]}, got {kind_of(value)}", value, KINDS[key.kind])
            else:
                typed[name] = value
        for key in keys:
            required = (self.plane in key.required_in if self.plane is not None
                        else set(key.required_in) == set(PLANES))
            if required and key.name not in table:
                where = "" if set(key.required_in) == set(PLANES) else \
                    f' (required with plane = "{self.plane}")'
                self.add(join_key(path, key.name), f"is missing{where}: {key.meaning}",
                         None, key.meaning)
        return typed

    def checked_table(self, path: str, table: Mapping[str, Any], keys: tuple[Key, ...],
                      what: str) -> dict[str, Any]:
        """`typed_table`, then `check_bounds` of its numbers."""
        typed = self.typed_table(path, table, keys, what)
        self.check_bounds(path, typed, keys)
        return typed

    def check_bounds(self, path: str, typed: dict[str, Any], keys: tuple[Key, ...]) -> None:
        """Check each number of ``typed`` whose key has `Bounds`: a valid one becomes a float,
        an invalid one is removed (so that the cross-checks skip it)."""
        for key in keys:
            if key.bounds is None or key.name not in typed:
                continue
            bounds = key.bounds
            value = self.number(join_key(path, key.name), typed[key.name],
                                positive=bounds.positive, low=bounds.low, high=bounds.high,
                                unit=bounds.unit, what=bounds.what, detail=bounds.detail)
            if value is None:
                del typed[key.name]
            else:
                typed[key.name] = value

    def number(self, key_path: str, value: float, *, positive: bool = False,
               low: float | None = None, high: float | None = None, unit: str = "",
               what: str = "the allowed range", detail: str = "") -> float | None:
        """``value`` if finite (> 0 if ``positive``, in low..high if given), else report.

        what names the range in the message, detail explains it (appended in brackets).
        """
        bracketed = f" [{unit}]" if unit else ""
        if not math.isfinite(value):
            allowed = "a finite number" + bracketed
            self.add(key_path, f"= {show(value)} is not allowed: expected {allowed}", value,
                     allowed)
        elif positive and value <= 0:
            allowed = "a number > 0" + bracketed
            self.add(key_path, f"= {show(value)} is not allowed: expected {allowed}", value,
                     allowed)
        elif low is not None and high is not None and not low <= value <= high:
            allowed = format_range(low, high, unit)
            self.add(key_path, f"= {show(value)} is outside {what} {allowed}"
                     + (f" ({detail})" if detail else ""), value, allowed)
        else:
            return float(value)
        return None

    def choice(self, key_path: str, value: str, allowed: tuple[str, ...]) -> str | None:
        """``value`` if it is one of ``allowed``, else report (with a did-you-mean)."""
        if value in allowed:
            return value
        self.add(key_path, f"= {show(value)} is not allowed: expected one of "
                 f"{format_choices(allowed)}{did_you_mean(value, allowed)}", value,
                 format_choices(allowed))
        return None

    def one_line(self, key_path: str, value: str, *, empty_ok: bool) -> None:
        """Report ``value`` unless it is one line of text (not blank unless ``empty_ok``)."""
        if "\n" in value or (not empty_ok and not value.strip()):
            allowed = "one line of text" + ("" if empty_ok else ", not empty")
            self.add(key_path, f"= {show(value)} is not allowed: expected {allowed}", value,
                     allowed)

    def model_label(self) -> str:
        """The model the file's joints belong to, in words."""
        if self.plane == "frontal":
            return f'frontal model with stance = "{self.stance}"'
        return "sagittal model"

    def known_joint(self, key_path: str, value: object, joint: str) -> bool:
        """True if ``joint`` is a joint of the file's model (or the model is unknown)."""
        if self.joints is None or joint in self.joints:
            return True
        self.add(key_path, f"= {show(value)} is not a joint of the {self.model_label()}"
                 f"{did_you_mean(joint, self.joints)}; allowed: {', '.join(self.joints)}",
                 value, ", ".join(self.joints))
        return False
