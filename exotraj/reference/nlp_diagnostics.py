"""What a failed or interrupted NLP solve leaves to say: the most violated bound of the last
iterate (so an infeasible plan names a time and a quantity, not the solver's status alone), and
the signals that arrived during the solve (CasADi turns them into a solver failure)."""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType
from typing import Any

import numpy as np

__all__ = ["noting_interrupts", "worst_inequality"]

#: Violations of the last iterate below this are round-off, not where the plan fails [-].
_VIOLATION_FLOOR = 1e-6
#: A torque row this close to its bound (a fraction of its motor) is at it [-].
_ACTIVE_TORQUE = 1e-3
#: Torque rows bound tighter than this (a fraction of the motor) are passive joints [-].
_PASSIVE_BOUND = 0.05


def worst_inequality(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, start: int,
                     n_margin: int, n_nodes: int, h: float, joints: tuple[str, ...]
                     ) -> tuple[float | None, str, float]:
    """(time [s], quantity, excess) of the most violated CoP margin, else torque, row of ``g``
    (the margins start at ``start``, then the torques; a passive joint's is named ``<joint>
    passive torque``); if none is violated, the motor torque
    row at its bound (excess 0: where the motors' share stops the motion, while equalities
    fail), else (None, "", 0)."""
    excess = np.clip(np.maximum(lbg - g, g - ubg), 0.0, None)
    margins, torques = excess[start:start + n_margin], excess[start + n_margin:]
    rows = n_margin // n_nodes
    names = ["x, heel side", "x, toe side", "y, right side", "y, left side"]
    if margins.size and margins.max() > _VIOLATION_FLOOR:
        i = int(np.argmax(margins))
        return (i // rows) * h, f"centre of pressure {names[i % rows]}", float(margins[i])
    if torques.size and torques.max() > _VIOLATION_FLOOR:
        i = int(np.argmax(torques))
        passive = ubg[start + n_margin + i] < _PASSIVE_BOUND  # a passive joint's band
        return ((i // len(joints)) * h,
                f"{joints[i % len(joints)]} {'passive ' if passive else ''}torque",
                float(torques[i]))
    tau = slice(start + n_margin, None)
    slack = np.minimum(ubg[tau] - g[tau], g[tau] - lbg[tau])
    slack[ubg[tau] < _PASSIVE_BOUND] = np.inf  # a passive joint's band, not a motor
    if slack.size and slack.min() < _ACTIVE_TORQUE:
        i = int(np.argmin(slack))
        return (i // len(joints)) * h, f"{joints[i % len(joints)]} torque", 0.0
    return None, "", 0.0


@contextmanager
def noting_interrupts() -> Iterator[list[BaseException]]:
    """Record what a signal handler raised during the block (Ctrl-C's ``KeyboardInterrupt``, a
    SIGTERM's ``Terminated``), then let it propagate as usual. Inside Ipopt CasADi swallows it
    and returns the status ``NonIpopt_Exception_Thrown``, indistinguishable in the solver's
    stats from a failure, so the caller raises it again instead of "infeasible"."""
    raised: list[BaseException] = []
    previous: dict[int, Callable[[int, FrameType | None], Any]] = {}

    def note(signum: int, frame: FrameType | None) -> None:
        try:
            previous[signum](signum, frame)
        except BaseException as err:
            raised.append(err)
            raise

    if threading.current_thread() is threading.main_thread():
        for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            handler = signal.getsignal(signum)
            if callable(handler):  # SIG_IGN / SIG_DFL: nothing of Python's to note
                previous[signum] = handler
                signal.signal(signum, note)
    try:
        yield raised
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
