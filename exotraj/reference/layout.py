"""Which model, support regions and joints a protocol is planned with, and that model built.

Shared by the plan (``plan``) and its static pre-checks (``precheck``), so that both judge a
protocol on the same model and the same support regions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.errors import ModelError
from exotraj.model import Exoskeleton, Patient, Robot, Seat, UrdfModel, build_urdf, robot_from_xml
from exotraj.protocol import Protocol
from exotraj.protocol.rules import support_region_m
from exotraj.reference.seat import SeatLayout, resolve_seat, seat_layout

__all__ = ["GRID_STEPS_S", "PlanLayout", "build_plan_robot", "grid_interval", "per_sample",
           "plan_layout"]


@dataclass(frozen=True, slots=True)
class PlanLayout:
    """Which model, support and joints a protocol uses.

    model: the URDF model's name; axis: the COG plan's axis (0 x sagittal, 1 y frontal);
    double: per phase, double stance?; regions: per phase (x_lo, x_hi, y_lo, y_hi) [m];
    stance_region: the stance foot's (x_lo, x_hi, y_lo, y_hi) [m]; free_foot: the free foot's
    frame (frontal) or None; free_ankle_y_m: its ankle's y [m]; seat: the chair (sagittal),
    None without one (a seated phase's region then reaches back to the seat's contact).
    """

    model: str
    axis: int
    double: np.ndarray
    regions: np.ndarray
    stance_region: tuple[float, float, float, float]
    free_foot: str | None
    free_ankle_y_m: float
    seat: SeatLayout | None = None


def plan_layout(protocol: Protocol, exo: Exoskeleton, seat: Seat | None = None) -> PlanLayout:
    """The layout of ``protocol`` on the device ``exo`` (with its ``seat``, if any)."""
    plate = exo.footplate
    x_lo, x_hi = plate.sagittal_support_m
    if protocol.plane == "sagittal":
        n = len(protocol.phases)
        feet = np.tile([x_lo, x_hi, -np.inf, np.inf], (n, 1))
        chair = None
        if seat is not None:
            chair = seat_layout(protocol, seat)
            feet[chair.seated, 0] = min(seat.x_m, x_lo)  # seated: back to the seat's contact
        return PlanLayout("sagittal", 0, np.zeros(n, bool), feet,
                          (x_lo, x_hi, -np.inf, np.inf), None, 0.0, chair)
    stance = protocol.stance or "right"
    regions, double = [], []
    for phase in protocol.phases:
        lo, hi, _ = support_region_m(plate, "frontal", stance, phase.support)
        regions.append([x_lo, x_hi, lo, hi])
        double.append(phase.support == "double")
    s_lo, s_hi, _ = support_region_m(plate, "frontal", stance, "single")
    free = "left" if stance == "right" else "right"
    half = 0.5 * plate.ankle_separation_m
    return PlanLayout(f"frontal_{stance}", 1, np.array(double), np.array(regions),
                      (x_lo, x_hi, s_lo, s_hi), f"{free}_foot", half if free == "left" else -half)


def build_plan_robot(protocol: Protocol, patient: Patient, exo: Exoskeleton
                     ) -> tuple[PlanLayout, UrdfModel, Robot]:
    """The layout, URDF and Pinocchio model ``protocol`` is planned with for ``patient``."""
    seat = resolve_seat(protocol, patient.segments(), exo)
    layout = plan_layout(protocol, exo, seat)
    urdf = build_urdf(layout.model, patient, exo, seat)
    robot = robot_from_xml(urdf.xml, layout.model)
    if robot.joint_names != protocol.joint_names:
        raise ModelError(f"model {layout.model} has joints {robot.joint_names}, the protocol "
                         f"{protocol.joint_names}")
    return layout, urdf, robot


#: Grid steps tried, largest first [s]: each divides common phase durations (0.5 s, 1.5 s, ...).
GRID_STEPS_S = (0.05, 0.04, 0.025, 0.02, 0.0125, 0.01, 0.005)


def grid_interval(preferred_s: float, keyframe_times_s: np.ndarray, rate_hz: float) -> float:
    """The largest step up to 1.25 x ``preferred_s`` that puts every keyframe on a node [s]."""
    for h in (step for step in GRID_STEPS_S if step <= 1.25 * preferred_s):
        ratios = np.asarray(keyframe_times_s) / h
        if np.all(np.abs(ratios - np.round(ratios)) < 1e-6):
            return h
    return 1.0 / rate_hz


def per_sample(values_per_phase: np.ndarray, phase_starts: np.ndarray, t: np.ndarray
                ) -> np.ndarray:
    """A per-phase value at each time (a phase owns (start, end]; t = 0 the first phase)."""
    index = np.clip(np.searchsorted(phase_starts, t, side="left") - 1, 0,
                    len(values_per_phase) - 1)
    return values_per_phase[index]
