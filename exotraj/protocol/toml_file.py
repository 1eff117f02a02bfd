"""A TOML file of the user's (a protocol, a device) read into a mapping, or one clear error
naming the file and what was expected."""

from __future__ import annotations

import os
import tomllib
from typing import Any

from exotraj.errors import ProtocolError
from exotraj.protocol.problem import Problem


def read_toml(path: str | os.PathLike[str], expected: str = "a UTF-8 TOML file",
              error: type[ProtocolError] = ProtocolError) -> dict[str, Any]:
    """The mapping of the TOML file ``path``; ``error`` (a ``ProtocolError``) naming the file,
    ``expected`` and why, if it cannot be read, is not UTF-8 or is not TOML."""
    try:
        with open(path, "rb") as file:
            return tomllib.load(file)
    except tomllib.TOMLDecodeError as err:
        text = f"TOML syntax error: {err}"
    except UnicodeDecodeError as err:
        text = f"is not UTF-8 text ({err.reason} at byte {err.start})"
    except OSError as err:
        text = f"cannot be read: {err.strerror or err}"
    problem = Problem(os.fspath(path), "", None, expected, text)
    raise error([problem.message], [problem])
