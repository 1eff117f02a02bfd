"""``ReportView``: one run (a plan or a simulation) made ready to draw, and ``build_view``.

Angles are in the clinical convention (flexion positive: the knee's sign is turned, since the
model's knee_pitch is negative in flexion; hip roll positive in abduction; ankle pitch positive
in dorsiflexion), torques with the sign of their joint's clinical angle. The animation and the
curves use every ``step``-th sample (about ``ANIMATION_RATE_HZ``); the margins and peaks are
taken over every sample of the run.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from exotraj.model import Exoskeleton, Robot
from exotraj.plots.report.kinematics import figure_chains, stick_points
from exotraj.protocol import Protocol
from exotraj.protocol.rules import support_region_m

__all__ = ["ANIMATION_RATE_HZ", "SIGN_CONVENTION", "GateRow", "ReportView", "build_view",
           "clinical_joint", "own_checks", "peak_ratio"]

#: Frames per second of the animation: smooth enough to follow a posture, small on the page.
ANIMATION_RATE_HZ = 25.0

#: Joint kind -> (therapist's word, sign from the model's angle to the clinical one).
CLINICAL = {
    "ankle_pitch": ("ankle dorsiflexion", 1.0),
    "knee_pitch": ("knee flexion", -1.0),
    "hip_pitch": ("hip flexion", 1.0),
    "hip_roll": ("hip abduction", 1.0),
    "ankle_roll": ("ankle roll", 1.0),  # + leg tilted outward over the foot (SIGN_CONVENTION)
}

SIGN_CONVENTION = (
    "Clinical convention: flexion positive (hip flexion, knee flexion), ankle dorsiflexion "
    "positive, hip abduction positive; ankle roll positive when the leg tilts outward over its "
    "foot; 0 deg = standing upright. A torque is positive when it drives its joint towards a "
    "positive angle. Sagittal exercises move both legs together: a sagittal torque and its "
    "motor limit are those of both legs.")


def clinical_joint(joint: str) -> tuple[str, float]:
    """(label, sign) of a URDF joint name in the clinical convention."""
    for side in ("right_", "left_"):
        if joint.startswith(side):
            word, sign = CLINICAL[joint.removeprefix(side)]
            return f"{side[:-1]} {word}", sign
    return CLINICAL[joint]


@dataclass(frozen=True, slots=True)
class ReportView:
    """One run ready to draw; arrays at the animation's samples ``rows`` (indices into the
    run's CSV rows), n = len(rows).

    points: figure point -> (n, 2) [m] in the view's plane (sagittal: x forward, z up; frontal:
    y left, z up, as seen from the front); angle_rad / reference_rad / torque_nm: (n, n_joints)
    clinical; com_m, zmp_m, zmp_ref_m, support_lo_m, support_hi_m: (n,) along the plane's axis
    [m]; plates_m: the footplates' (low, high) along that axis [m]; phases: (start [s], end [s],
    label); margin_m: smallest distance of the ZMP to its support edge over every sample [m]
    (< 0: outside) at margin_time_s; peak_torque_nm: largest |torque| per joint over every
    sample [N m]; columns: the CSV's own columns at ``rows``, as written; checks: (name,
    passed, detail) of the run's checks.
    """

    view_id: str
    title: str
    kind: str
    plane: str
    facts: tuple[tuple[str, str], ...]
    rows: np.ndarray
    time_s: np.ndarray
    joint_names: tuple[str, ...]
    joint_labels: tuple[str, ...]
    angle_rad: np.ndarray
    reference_rad: np.ndarray | None
    torque_nm: np.ndarray
    torque_limit_nm: np.ndarray
    peak_torque_nm: np.ndarray
    mass_kg: float
    points: dict[str, np.ndarray]
    chains: tuple[tuple[str, ...], ...]
    com_m: np.ndarray
    zmp_m: np.ndarray
    zmp_ref_m: np.ndarray | None
    support_lo_m: np.ndarray
    support_hi_m: np.ndarray
    plates_m: tuple[tuple[float, float], ...]
    seat_m: tuple[float, float] | None
    phases: tuple[tuple[float, float, str], ...]
    margin_m: float
    margin_time_s: float
    checks: tuple[tuple[str, bool, str], ...]
    columns: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.rows)
        for name in ("time_s", "angle_rad", "torque_nm", "com_m", "zmp_m", "support_lo_m",
                     "support_hi_m"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"ReportView.{name}: {len(getattr(self, name))} samples, "
                                 f"expected {n} (one per row)")
        for value in (*self.points.values(), *self.columns.values(), self.rows, self.time_s,
                      self.angle_rad, self.torque_nm, self.com_m, self.zmp_m):
            value.flags.writeable = False

    @property
    def axis_name(self) -> str:
        return "y" if self.plane == "frontal" else "x"

    @property
    def passed(self) -> bool:
        return all(ok for _, ok, _ in self.checks)


@dataclass(frozen=True, slots=True)
class GateRow:
    """One line of ``check --report``'s table: label, passed, what it says, its view's id
    (None: the run has no view, e.g. an infeasible plan)."""

    label: str
    passed: bool
    detail: str
    view_id: str | None


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "run"


def _phases(protocol: Protocol | None) -> tuple[tuple[float, float, str], ...]:
    if protocol is None:
        return ()
    out, t = [], 0.0
    for i, phase in enumerate(protocol.phases):
        out.append((t, t + phase.duration_s, phase.label or f"phase {i + 1}"))
        t += phase.duration_s
    return tuple(out)


def _support(columns: dict[str, np.ndarray], plane: str, stance: str, exo: Exoskeleton
             ) -> tuple[np.ndarray, np.ndarray]:
    """The ZMP region along the plane's axis at every sample [m] (``support_region_m``)."""
    n = len(columns["time_s"])
    plate = exo.footplate
    if plane != "frontal":
        lo, hi, _ = support_region_m(plate, "sagittal")
        return np.full(n, lo), np.full(n, hi)
    if "double_stance" in columns:  # a plan
        double = columns["double_stance"] > 0.5
    else:  # a simulation: stance code 0 is double stance
        double = columns["stance"] < 0.5
    d_lo, d_hi, _ = support_region_m(plate, "frontal", stance, "double")
    s_lo, s_hi, _ = support_region_m(plate, "frontal", stance, "single")
    return np.where(double, d_lo, s_lo), np.where(double, d_hi, s_hi)


def _plates(plane: str, exo: Exoskeleton) -> tuple[tuple[float, float], ...]:
    plate = exo.footplate
    if plane != "frontal":
        return (plate.sagittal_support_m,)
    half, width = 0.5 * plate.ankle_separation_m, plate.frontal_half_width_m
    return ((-half - width, -half + width), (half - width, half + width))


def _plane_points(robot: Robot, angle_rad: np.ndarray, trunk_length_m: float,
                  exo: Exoskeleton, sagittal: bool) -> dict[str, np.ndarray]:
    """The figure's points in the view's plane, plus the drawn feet."""
    world = stick_points(robot, angle_rad, trunk_length_m)
    horizontal = 0 if sagittal else 1
    points = {name: p[:, [horizontal, 2]] for name, p in world.items()}
    n = angle_rad.shape[0]
    if sagittal:  # the foot from heel to toe on the plate, through the ankle
        plate = exo.footplate
        points["heel"] = np.tile([-plate.heel_m, 0.0], (n, 1))
        points["toe"] = np.tile([0.8 * plate.toe_m, 0.0], (n, 1))
    else:  # the free foot's sole, as wide as its plate
        half = exo.footplate.frontal_half_width_m * 0.8
        points["free_sole_in"] = points["free_sole"] - [half, 0.0]
        points["free_sole_out"] = points["free_sole"] + [half, 0.0]
    return points


def _seat(seat: object) -> tuple[float, float] | None:
    """(height [m], front edge x [m]) of a plan's seat, if it has one (None: no chair)."""
    if seat is None:
        return None
    get = seat.get if isinstance(seat, dict) else lambda k, d=None: getattr(seat, k, d)
    height = get("height_m")
    front = next((get(key) for key in ("front_edge_x_m", "front_x_m", "edge_x_m", "x_m")
                  if get(key) is not None), -0.30)
    if height is None:
        return None
    return float(height), float(front if front is not None else -0.30)


def _rows(time_s: np.ndarray) -> np.ndarray:
    n = len(time_s)
    rate_hz = (n - 1) / (time_s[-1] - time_s[0]) if n > 1 and time_s[-1] > time_s[0] else 1.0
    step = max(1, int(round(rate_hz / ANIMATION_RATE_HZ)))
    rows = np.arange(0, n, step)
    return rows if rows[-1] == n - 1 else np.append(rows, n - 1)


def build_view(*, title: str, kind: str, columns: dict[str, np.ndarray], robot: Robot,
               protocol: Protocol | None, mass_kg: float, trunk_length_m: float,
               facts: tuple[tuple[str, str], ...], exo: Exoskeleton,
               checks: tuple[tuple[str, bool, str], ...] = (),
               reference_rad: np.ndarray | None = None, seat: object = None) -> ReportView:
    """A ``ReportView`` of one run: ``columns`` as in its CSV (reference.csv or
    simulation.csv), ``robot`` the model it ran on, ``reference_rad`` (n_samples, n_joints)
    the planned angles of a simulation [rad]; ``mass_kg``: the patient's, for N m/kg."""
    plane = protocol.plane if protocol is not None else (
        "frontal" if "com_y_m" in columns else "sagittal")
    stance = (protocol.stance if protocol is not None else None) or "right"
    axis = "y" if plane == "frontal" else "x"
    names = robot.joint_names
    signs = np.array([clinical_joint(j)[1] for j in names])
    angle = np.column_stack([columns[f"{j}_rad"] for j in names])
    torque_key = "nm" if kind == "plan" else "motor_nm"
    torque = np.column_stack([columns[f"{j}_{torque_key}"] for j in names])
    lo, hi = _support(columns, plane, stance, exo)
    # With a chair the footplate's own centre of pressure is what can tip it (the whole
    # reaction's ZMP lies behind the heel while the seat carries the body).
    zmp = columns.get(f"feet_zmp_{axis}_m", columns[f"zmp_{axis}_m"])
    slack = np.minimum(zmp - lo, hi - zmp)
    worst = int(np.argmin(slack))
    rows = _rows(columns["time_s"])
    if reference_rad is not None and np.shape(reference_rad) != angle.shape:
        reference_rad = None  # not sampled as the run: not drawn against it
    ref_key = f"zmp_ref_{axis}_m"
    zmp_ref = columns[ref_key][rows] if ref_key in columns else None
    return ReportView(
        view_id=_slug(title), title=title, kind=kind, plane=plane, facts=facts, rows=rows,
        time_s=columns["time_s"][rows], joint_names=names,
        joint_labels=tuple(clinical_joint(j)[0] for j in names),
        angle_rad=angle[rows] * signs,
        reference_rad=None if reference_rad is None else reference_rad[rows] * signs,
        torque_nm=torque[rows] * signs, torque_limit_nm=np.asarray(robot.max_torque_nm),
        peak_torque_nm=np.abs(torque).max(axis=0), mass_kg=mass_kg,
        points=_plane_points(robot, angle[rows], trunk_length_m, exo, plane != "frontal"),
        chains=figure_chains(plane != "frontal"), com_m=columns[f"com_{axis}_m"][rows],
        zmp_m=zmp[rows], zmp_ref_m=None if zmp_ref is None or np.isnan(zmp_ref).all()
        else zmp_ref, support_lo_m=lo[rows], support_hi_m=hi[rows],
        plates_m=_plates(plane, exo), seat_m=_seat(seat), phases=_phases(protocol),
        margin_m=float(slack[worst]), margin_time_s=float(columns["time_s"][worst]),
        checks=checks, columns={k: np.asarray(v)[rows] for k, v in columns.items()})


def peak_ratio(view: ReportView) -> tuple[int, float]:
    """The joint nearest its motor limit and |torque| / limit there (over every sample)."""
    ratios = view.peak_torque_nm / view.torque_limit_nm
    j = int(np.argmax(ratios))
    return j, float(ratios[j]) if math.isfinite(ratios[j]) else 0.0


def own_checks(view: ReportView, robot: Robot, angle_rad: np.ndarray
               ) -> tuple[tuple[str, bool, str], ...]:
    """A plan's verdicts from its own numbers: the ZMP inside its support region, the joint
    angles ``angle_rad`` (n_samples, n_joints) [rad] inside the model's ranges, the torques
    under the motors' limits (every sample)."""
    zmp = (f"ZMP margin to the footplate edge {view.margin_m * 1000:.1f} mm at "
           f"{view.margin_time_s:.2f} s (along {view.axis_name})")
    below = angle_rad - robot.lower_rad
    above = robot.upper_rad - angle_rad
    room = np.minimum(below, above).min(axis=0)
    j_room = int(np.argmin(room))
    joints = (f"closest to its range: {view.joint_labels[j_room]}, "
              f"{math.degrees(room[j_room]):.1f} deg inside")
    j, ratio = peak_ratio(view)
    torque = (f"peak {view.joint_labels[j]} {view.peak_torque_nm[j]:.0f} N m = "
              f"{ratio * 100:.0f} % of its motor limit {view.torque_limit_nm[j]:.0f} N m")
    return (("zmp_region", view.margin_m >= 0.0, zmp),
            ("joint_limits", bool(room[j_room] >= 0.0), joints),
            ("torque_limits", ratio <= 1.0, torque))
