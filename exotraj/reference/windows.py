"""Long protocols planned in windows joined at rest at the start posture.

The whole-protocol joint NLP and COG QP grow with the protocol (about 3 MB of planning memory
per second of exercise, mostly CasADi's graph and Hessian and Ipopt/MUMPS's factorisation), and
Ipopt's time grows faster than the number of nodes. A protocol longer than ``PLAN_WINDOW_S``
is therefore planned as a sequence of windows, each an ordinary protocol of consecutive phases
planned on its own, so that time and memory grow linearly with the duration (one window's
problem at a time; only the sampled output grows).

A window may end only at a **join**: a rest keyframe (``rests.rest_keyframes``) where the
protocol is back at its start, in the same support: the start posture (every joint), the
start's ZMP target, the free foot down, and the phases on both sides in the start phase's
support, on the output grid. Every plan is at rest at its start and at its end (zero joint
velocity and acceleration, the COG at rest over the ZMP target), and here the window before a
join also meets the whole start posture there (``WindowJoin.end_whole``; a frontal keyframe in
double stance otherwise fixes only the stance ankle), which is the posture the next window
starts from. So the angle, velocity and acceleration are continuous across a join, as is the
COG reference. The NLP grid of every window is the whole protocol's (``WindowJoin.interval_s``),
so that the joined nodes are one grid.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from exotraj.errors import InfeasiblePlan
from exotraj.protocol import Phase, Protocol
from exotraj.reference.cog_reference import CogReference
from exotraj.reference.joint_nodes import JointNodes
from exotraj.reference.plan_result import Plan
from exotraj.reference.rests import hold_phases, known_postures, rest_keyframes
from exotraj.reference.seat import SeatPlan

__all__ = ["MAX_WINDOW_S", "PLAN_WINDOW_S", "Window", "WindowJoin", "in_protocol_terms",
           "join_plans", "split_windows"]

#: Target length of a window [s]: a protocol up to this long is planned whole (every shipped
#: exercise); a longer one in windows of up to this length where its joins allow. A window of
#: up to 30 s peaks at about 90 MB over the planner's ~120 MB of imports, in about 0.13x its
#: duration of CPU time (benchmarks/bench_plan.py; windows of 10 s: 40 MB less, the same time).
PLAN_WINDOW_S = 30.0
#: The longest window [s] (a stretch of protocol without a join): about 1.8 GB to plan.
MAX_WINDOW_S = 600.0


@dataclass(frozen=True, slots=True)
class WindowJoin:
    """How one window of a windowed plan is planned: ``interval_s``, the whole protocol's NLP
    grid step [s]; ``end_whole``: the window's last keyframe (a join) met in every joint."""

    interval_s: float
    end_whole: bool


@dataclass(frozen=True, slots=True)
class Window:
    """A stretch of a protocol from ``start_s`` [s], as the protocol ``protocol`` that starts at
    rest there; ``phase_index``: the whole protocol's index of each of its phases (a hold
    longer than a window is planned in pieces, ``_split_holds``); ``last``: the stretch ends
    the protocol."""

    start_s: float
    protocol: Protocol
    phase_index: tuple[int, ...]
    last: bool


def _split_holds(protocol: Protocol, window_s: float) -> tuple[Protocol, tuple[int, ...]]:
    """``protocol`` with each hold longer than ``window_s`` [s] cut into holds of ``window_s``
    (the last one shorter), and the original index of each phase: a hold is at rest at both
    ends, so its pieces meet at joins."""
    phases: list[Phase] = []
    index: list[int] = []
    for i, (phase, hold) in enumerate(zip(protocol.phases, hold_phases(protocol), strict=True)):
        n_pieces = int(np.ceil(phase.duration_s / window_s - 1e-9)) if hold else 1
        for k in range(n_pieces):
            duration = (window_s if k < n_pieces - 1
                        else phase.duration_s - (n_pieces - 1) * window_s)
            piece = phase if n_pieces == 1 else dataclasses.replace(
                phase, duration_s=duration, stop=phase.stop and k == n_pieces - 1)
            if k > 0:  # the start values belong to the first piece
                piece = dataclasses.replace(piece, start_posture_rad=(),
                                            start_zmp_target_m=None, start_zmp_target_y_m=None)
            phases.append(piece)
            index.append(i)
    return dataclasses.replace(protocol, phases=tuple(phases)), tuple(index)


def _joins(protocol: Protocol) -> np.ndarray:
    """(n_keyframes,) True at the keyframes a window may end at (module docstring): a rest
    keyframe of a known posture, on the output grid, the foot down, in the same support on
    both sides; frontal, also the start posture and ZMP target."""
    keys, times = protocol.keyframes_rad, protocol.keyframe_times_s
    support = [phase.support for phase in protocol.phases]
    same = np.array([a == b for a, b in zip(support[:-1], support[1:], strict=True)])
    on_grid = np.abs(times * protocol.rate_hz - np.round(times * protocol.rate_hz)) < 1e-6
    join = (rest_keyframes(protocol) & known_postures(protocol) & on_grid
            & (protocol.foot_lifts_m == 0.0) & np.r_[False, same, False])
    if protocol.plane == "frontal":  # a double-stance keyframe fixes only the stance ankle
        join &= (np.all(keys == keys[0], axis=1)
                 & (protocol.zmp_targets_m == protocol.zmp_targets_m[0])
                 & np.array([False] + [s == "double" for s in support]))
    join[[0, -1]] = False
    return join


def _cuts(protocol: Protocol, window_s: float) -> list[int]:
    """The keyframes the windows start at, 0 first: each window as long as possible up to
    ``window_s`` [s] (longer only where there is no join before); InfeasiblePlan where a
    stretch without a join is longer than ``MAX_WINDOW_S``."""
    times = protocol.keyframe_times_s
    joins = np.flatnonzero(_joins(protocol))
    cuts = [0]
    while times[-1] - times[cuts[-1]] > window_s:
        later = joins[joins > cuts[-1]]
        within = later[times[later] - times[cuts[-1]] <= window_s + 1e-9]
        if within.size == 0 and later.size == 0:
            break
        cuts.append(int(within[-1] if within.size else later[0]))
    ends = cuts[1:] + [len(times) - 1]
    for start, end in zip(cuts, ends, strict=True):
        if times[end] - times[start] > MAX_WINDOW_S:
            raise InfeasiblePlan(
                f"{protocol.source or protocol.name}: from t = {times[start]:g} s to "
                f"{times[end]:g} s the motion is never at rest at a known posture (frontal: at "
                f"the start posture in double stance): a plan is made in windows of at most "
                f"{MAX_WINDOW_S:g} s joined there; add a short hold at least every "
                f"{MAX_WINDOW_S:g} s")
    return cuts


def split_windows(protocol: Protocol, window_s: float | None = None) -> tuple[Window, ...]:
    """``protocol`` in windows (module docstring) of up to ``window_s`` [s] (default
    ``PLAN_WINDOW_S``); one window, ``protocol`` itself, if it lasts at most that."""
    window_s = PLAN_WINDOW_S if window_s is None else window_s
    if protocol.duration_s <= window_s:
        return (Window(0.0, protocol, tuple(range(len(protocol.phases))), True),)
    refined, index = _split_holds(protocol, window_s)
    cuts = _cuts(refined, window_s)
    times, joints = refined.keyframe_times_s, refined.joint_names
    frontal = protocol.plane == "frontal"
    windows = []
    for first, end in zip(cuts, cuts[1:] + [len(refined.phases)], strict=True):
        phases = list(refined.phases[first:end])
        posture = tuple(zip(joints, (float(x) for x in refined.keyframes_rad[first]),
                            strict=True))
        target = float(refined.zmp_targets_m[first])
        phases[0] = dataclasses.replace(
            phases[0], start_posture_rad=posture,
            start_zmp_target_m=None if frontal else target,
            start_zmp_target_y_m=target if frontal else None)
        windows.append(Window(float(times[first]),
                              dataclasses.replace(protocol, phases=tuple(phases)),
                              index[first:end], end == len(refined.phases)))
    return tuple(windows)


_PHASE = re.compile(r"phases\[(\d+)\]")
_TIME = re.compile(r"t = (-?\d+(?:\.\d+)?) s")


def in_protocol_terms(text: str, window: Window) -> str:
    """A window's message with its phase numbers and times those of the whole protocol."""
    def phase(match: re.Match[str]) -> str:
        k = int(match.group(1))
        return f"phases[{window.phase_index[k] if k < len(window.phase_index) else k}]"

    text = _PHASE.sub(phase, text)
    return _TIME.sub(lambda m: f"t = {float(m.group(1)) + window.start_s:.3f} s", text)


def reraised_in_protocol_terms(err: InfeasiblePlan, window: Window) -> InfeasiblePlan:
    """``err`` of a window as an InfeasiblePlan in the whole protocol's terms."""
    return InfeasiblePlan(in_protocol_terms(str(err), window),
                          detail=in_protocol_terms(err.detail, window), problems=err.problems)


def _fields(item: Any) -> dict[str, Any]:
    """A dataclass's fields by name (the arrays not copied)."""
    return {f.name: getattr(item, f.name) for f in dataclasses.fields(item)}


def _concatenate(parts: list[dict[str, Any]], name: str, overlap: bool,
                 offsets: list[float] | None = None) -> np.ndarray:
    """Field ``name`` of every window, joined (the join sample once if ``overlap``; times
    shifted by ``offsets``), each window's copy released as it goes."""
    out = []
    for k, part in enumerate(parts):
        values = np.asarray(part.pop(name))
        values = values[1:] if overlap and k > 0 else values
        out.append(values + offsets[k] if offsets is not None else values)
    return np.concatenate(out)


def _join_nodes(nodes: list[JointNodes], solved: list[JointNodes]) -> JointNodes:
    """The windows' ``nodes`` joined; iterations and times of the ``solved`` ones."""
    parts = [_fields(n) for n in nodes]
    return JointNodes(
        nodes[0].interval_s, angle_rad=_concatenate(parts, "angle_rad", True),
        velocity_rad_s=_concatenate(parts, "velocity_rad_s", True),
        acceleration_rad_s2=_concatenate(parts, "acceleration_rad_s2", True),
        jerk_rad_s3=_concatenate(parts, "jerk_rad_s3", False),
        contact_force_n=_concatenate(parts, "contact_force_n", True),
        status=", ".join(sorted({n.status for n in nodes})),
        iterations=sum(n.iterations for n in solved),
        build_time_s=sum(n.build_time_s for n in solved),
        solve_time_s=sum(n.solve_time_s for n in solved))


def _join_cog(cogs: list[CogReference], offsets: list[float]) -> CogReference:
    parts = [_fields(c) for c in cogs]
    arrays = {name: _concatenate(parts, name, True, offsets if name == "time_s" else None)
              for name in ("time_s", "com_m", "com_vel_m_s", "com_acc_m_s2", "zmp_m",
                           "zmp_ref_m", "jerk_m_s3", "zmp_lower_m", "zmp_upper_m")}
    return CogReference(**arrays, method=cogs[0].method, solver_status=tuple(sorted(
        {s for c in cogs for s in c.solver_status})),
        solve_time_s=sum(c.solve_time_s for c in cogs))


def _join_seat(seats: list[SeatPlan | None], offsets: list[float]) -> SeatPlan | None:
    present = [(s, o) for s, o in zip(seats, offsets, strict=True) if s is not None]
    if not present:
        return None
    parts = [_fields(s) for s, _ in present]
    return SeatPlan(present[0][0].seat, seat_force_n=_concatenate(parts, "seat_force_n", True),
                    feet_zmp_x_m=_concatenate(parts, "feet_zmp_x_m", True),
                    seated=_concatenate(parts, "seated", True),
                    seat_off_s=tuple(t + o for s, o in present for t in s.seat_off_s),
                    touchdown_s=tuple(t + o for s, o in present for t in s.touchdown_s))


#: The Plan's per-sample arrays (joined; the join sample once).
_SAMPLED = ("angle_rad", "velocity_rad_s", "acceleration_rad_s2", "torque_nm", "com_m",
            "zmp_m", "hip_position_m", "pelvis_attitude_rad", "foot_m", "contact_force_n",
            "double_stance", "support_lower_m", "support_upper_m")


def join_plans(protocol: Protocol, windows: tuple[Window, ...],
               plan_window: Callable[[Window], Plan]) -> Plan:
    """The plan of ``protocol`` from ``plan_window`` of each of its ``windows``, joined: one
    window's plan at a time is kept as its arrays, and each joined array is built while the
    windows' copies are released."""
    parts: list[dict[str, Any]] = []
    fresh: dict[int, dict[str, Any]] = {}  # each plan once (a repeated window's is reused)
    for window in windows:
        plan = plan_window(window)
        parts.append(_fields(plan))
        # keyed by its nodes, kept alive here (small): a freed plan's id could come back
        fresh.setdefault(id(plan.nodes), {"timings_s": plan.timings_s, "nodes": plan.nodes})
    offsets = [w.start_s for w in windows]
    first = parts[0]
    time_s = _concatenate(parts, "time_s", True, offsets)
    sampled = {name: _concatenate(parts, name, True) for name in _SAMPLED}
    timings: dict[str, float] = {}
    for part in fresh.values():  # the time spent: each plan once
        for key, value in part["timings_s"]:
            timings[key] = timings.get(key, 0.0) + value
    notes = _unique(in_protocol_terms(note, w) for part, w in zip(parts, windows, strict=True)
                    for note in part["notes"])
    return Plan(protocol, first["patient"], first["urdf_xml"], first["robot_name"], time_s,
                first["joint_names"], cog=_join_cog([p.pop("cog") for p in parts], offsets),
                nodes=_join_nodes([p.pop("nodes") for p in parts],
                                  [f["nodes"] for f in fresh.values()]),
                timings_s=tuple(timings.items()), notes=notes,
                seat=_join_seat([p.pop("seat") for p in parts], offsets),
                exoskeleton=first["exoskeleton"], **sampled)


def _unique(items: Iterable[str]) -> tuple[str, ...]:
    return tuple(dict.fromkeys(items))
