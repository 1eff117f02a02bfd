"""What every command shares: the exit codes, the usage error, the output folder a command
writes, per-joint option values and the progress line on stderr.

Exit codes: ``EXIT_OK`` (0) success; ``EXIT_FAILED`` (1) the job ran but its result failed (an
infeasible plan, a lost equilibrium, a failed check; files are still written to look at) or
writing its files failed (a full disk: ``OutputWriteError``, the earlier output kept);
``EXIT_INVALID`` (2) invalid input (the message names the file or option, the value and what is
allowed), including a refused ``--out``; ``EXIT_INTERRUPTED`` (130) Ctrl-C;
``EXIT_TERMINATED`` (143) SIGTERM (128 + the signal's number; SIGHUP 129). After 130 or 143 an
earlier output is kept and no temporary is left.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from functools import wraps
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from exotraj.errors import ExotrajError

if TYPE_CHECKING:
    from exotraj.export.output_folder import OutputTarget

__all__ = [
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_OK",
    "EXIT_TERMINATED",
    "ExotrajUsageError",
    "OutputWriteError",
    "check_exercise_name",
    "claim_output",
    "holding_outputs",
    "per_joint",
    "say",
    "verification_exit",
    "writing",
]

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_TERMINATED = 143


class ExotrajUsageError(ExotrajError):
    """A wrong combination or value of command-line options (exit 2)."""


class OutputWriteError(ExotrajError):
    """Writing a command's files failed after it computed (exit 1; the earlier output kept)."""

    def __init__(self, path: Path, error: OSError) -> None:
        self.path = path
        self.error = error
        where = error.filename or path
        super().__init__(f"could not write {where}: {error.strerror or error}; "
                         f"nothing was changed at {path}")


def claim_output(args: argparse.Namespace, path: str | os.PathLike[str]) -> OutputTarget:
    """``prepare_output(path)`` for ``args.command``, held (lock, signal handlers) until the
    command returns: ``main`` closes it. Call it right after the options are checked, before
    computing: a refused folder is exit 2 with nothing computed."""
    from exotraj.export.output_folder import prepare_output

    target = prepare_output(path, command=args.command)
    stack = getattr(args, "cleanup", None)
    if stack is not None:
        stack.enter_context(target)
    return target


def holding_outputs(run: Callable[[argparse.Namespace], int]
                    ) -> Callable[[argparse.Namespace], int]:
    """``run`` with the output folders it claims closed when it returns, also when it is
    called without ``main`` (which holds them itself), e.g. through a test's own parser."""

    @wraps(run)
    def command(args: argparse.Namespace) -> int:
        if getattr(args, "cleanup", None) is not None:
            return run(args)
        with ExitStack() as cleanup:
            args.cleanup = cleanup
            try:
                return run(args)
            finally:
                del args.cleanup

    return command


@contextmanager
def writing(target: OutputTarget) -> Iterator[Path]:
    """``target.write()`` with an ``OSError`` (ENOSPC, EACCES) turned into ``OutputWriteError``."""
    try:
        with target.write() as folder:
            yield folder
    except OSError as err:
        raise OutputWriteError(target.path, err) from err


_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_\-]*")


def check_exercise_name(name: str, option: str = "--exercise",
                        file_option: str = "--protocol") -> str:
    """``name`` if it can name a shipped exercise; a path (or anything else that is not a
    plain name) is an ``ExotrajUsageError`` pointing at ``file_option``."""
    if _NAME.fullmatch(name):
        return name
    raise ExotrajUsageError(
        f"{option} {name!r}: expected the name of a shipped exercise (see `exotraj list`); "
        f"for a protocol file use {file_option} {name}"
    )


def per_joint(values: list[float], option: str, n: int) -> np.ndarray:
    """One positive finite value for all ``n`` joints, or one per joint, as an (n,) array;
    ``ExotrajUsageError`` naming ``option`` otherwise."""
    if len(values) not in (1, n):
        raise ExotrajUsageError(
            f"{option} {' '.join(f'{v:g}' for v in values)}: got {len(values)} values, "
            f"expected 1 (all joints) or {n} (one per joint)"
        )
    bad = [v for v in values if not (np.isfinite(v) and v > 0)]
    if bad:
        raise ExotrajUsageError(f"{option} {bad[0]:g}: expected values > 0")
    return np.broadcast_to(np.array(values, dtype=float), (n,)).copy()


def say(command: str, message: str) -> None:
    """A progress line of ``command`` on stderr."""
    print(f"exotraj {command}: {message}", file=sys.stderr, flush=True)


def verification_exit(problems: list[str]) -> int:
    """Print each failed verification of a design on stderr; ``EXIT_FAILED`` if there is one
    (the files are written, to look at), else ``EXIT_OK``."""
    for line in problems:
        print(f"exotraj design: verification failed: {line}", file=sys.stderr)
    return EXIT_FAILED if problems else EXIT_OK
