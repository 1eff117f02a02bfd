"""What every command shares: the exit codes, the usage error, per-joint option values and the
progress line on stderr.

Exit codes: ``EXIT_OK`` (0) success; ``EXIT_FAILED`` (1) the job ran but its result failed (an
infeasible plan, a lost equilibrium, a failed check; files are still written to look at);
``EXIT_INVALID`` (2) invalid input (the message names the file or option, the value and what is
allowed); ``EXIT_INTERRUPTED`` (130) Ctrl-C or SIGTERM (earlier output kept, no temporary left).
"""

from __future__ import annotations

import sys

import numpy as np

from exotraj.errors import ExotrajError

__all__ = [
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_INVALID",
    "EXIT_OK",
    "ExotrajUsageError",
    "per_joint",
    "say",
]

EXIT_OK, EXIT_FAILED, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130


class ExotrajUsageError(ExotrajError):
    """A wrong combination or value of command-line options (exit 2)."""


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
