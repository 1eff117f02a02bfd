"""Exceptions of exotraj: one base class, one subclass per stage.

Every message names what was wrong (the field or file), the value, and what is allowed.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = [
    "DesignError",
    "EquilibriumLost",
    "ExotrajError",
    "InfeasiblePlan",
    "ModelError",
    "OutputFolderError",
    "OutputInUse",
    "PatientError",
    "ProtocolError",
    "SimulationInputError",
    "Terminated",
]


class ExotrajError(Exception):
    """Base class of every error exotraj raises on purpose."""


class PatientError(ExotrajError, ValueError):
    """A patient or exoskeleton parameter is outside its allowed range."""

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is invalid: expected {allowed}")


class ModelError(ExotrajError, ValueError):
    """A URDF or Pinocchio model does not have the structure exotraj needs."""


class ProtocolError(ExotrajError, ValueError):
    """A protocol file is invalid; ``problems`` holds one line per problem found, ``details``
    the same problems as data where the raiser has them (``exotraj.protocol.Problem``)."""

    def __init__(self, problems: list[str], details: Sequence[object] = ()) -> None:
        self.problems = list(problems)
        self.details = tuple(details)
        super().__init__("\n".join(self.problems))


class InfeasiblePlan(ExotrajError):
    """A protocol cannot be planned within the support region and the device limits.

    The message says, in the protocol's words, which phase and what to change; ``detail`` keeps
    the solver's own words (for a CLI ``--verbose``), "" if none; ``problems`` the problems as data
    where the raiser has them (``exotraj.reference.precheck.PrecheckProblem``).
    """

    def __init__(self, message: str, *, detail: str = "",
                 problems: Sequence[object] = ()) -> None:
        self.detail = detail
        self.problems = tuple(problems)
        super().__init__(message)


class DesignError(ExotrajError):
    """The robust controller design failed or could not be verified."""


class EquilibriumLost(ExotrajError):
    """The ZMP left the support region during a simulation."""

    def __init__(self, time_s: float, direction: str, zmp_m: float) -> None:
        self.time_s = time_s
        self.direction = direction
        self.zmp_m = zmp_m
        super().__init__(
            f"equilibrium lost {direction} at t = {time_s:.3f} s (ZMP = {zmp_m:+.4f} m)"
        )


class SimulationInputError(ExotrajError, ValueError):
    """An option of ``simulate`` / ``check`` is invalid (the message says what is allowed)."""


class OutputFolderError(ExotrajError):
    """An output folder (``--out``) cannot be written, found before anything is computed.

    ``path`` is the folder as exotraj resolved it, ``reason`` what is wrong with it and ``hint``
    what the user can do; the message is the one line ``path: reason; hint``. The command line
    maps it to exit code 2 (a usage error: nothing was written, nothing was computed).
    """

    def __init__(self, path: str, reason: str, hint: str) -> None:
        self.path = path
        self.reason = reason
        self.hint = hint
        super().__init__(f"{path}: {reason}; {hint}")


class OutputInUse(OutputFolderError):
    """Another exotraj process holds the lock of the same output folder."""

    def __init__(self, path: str, pid: int | None, lock_path: str) -> None:
        self.pid = pid
        self.lock_path = lock_path
        holder = f"process {pid}" if pid is not None else "another process"
        super().__init__(
            path,
            f"in use by {holder} (lock {lock_path})",
            "wait for that run to finish or choose another --out",
        )


class Terminated(BaseException):
    """A termination signal (SIGTERM, SIGHUP) turned into an exception while exotraj writes.

    Like ``KeyboardInterrupt`` it is a ``BaseException``, so ``except Exception`` does not
    swallow it and every ``finally`` on the way out runs (this is how temporaries are removed).
    ``signum`` is the signal's number; the command line exits with ``128 + signum``.
    """

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(f"terminated by signal {signum}")
