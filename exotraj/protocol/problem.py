"""One problem of a protocol file, as data: where it is, the value found and what is allowed.

`ProtocolError.problems` keeps the one-line strings (each a `Problem.message`);
`ProtocolError.details` holds the `Problem`s themselves, for tools (a future
``exotraj validate --json``: `Problem.as_dict`).
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass
from typing import Any

__all__ = ["Problem", "json_value"]


@dataclass(frozen=True, slots=True)
class Problem:
    """One problem of one protocol.

    source: the file (or e.g. "<test>") it is in; key: the key path (``phases[2].duration_s``),
    "" for the file as a whole; value: the value as parsed (None where the key is missing or
    the file unreadable); allowed: what is allowed there, in words (``1..100000 N m/rad``);
    text: the message after the key path (``= 0.31 is outside ...``).
    """

    source: str
    key: str
    value: Any
    allowed: str
    text: str

    @property
    def message(self) -> str:
        """The one-line form: ``<source>: <key> <text>``."""
        where = f"{self.key} " if self.key else ""
        return f"{self.source}: {where}{self.text}"

    def as_dict(self) -> dict[str, Any]:
        """``{"key", "value", "allowed", "message"}``, every value JSON-serialisable."""
        return {"key": self.key, "value": json_value(self.value), "allowed": self.allowed,
                "message": self.message}


def json_value(value: Any) -> Any:
    """``value`` as strict JSON can hold it: non-finite floats and dates as strings, tables and
    arrays element by element."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)  # "nan", "inf", "-inf"
    if isinstance(value, dict):
        return {str(key): json_value(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [json_value(item) for item in value]
    if isinstance(value, datetime.date | datetime.time):
        return value.isoformat()
    return value
