"""What therapists change (claim 20): re-designs for a new compliance, posture or patient.

Every design here is the ``exotraj design`` pipeline (``design_controller``, verified by
``check_design``) on the Pinocchio linearization of the patient at one posture, timed so that
the cost of re-designing when a protocol is planned is known (``design_time_s``: linearize,
choose the scalings, synthesize, verify).

- ``design_point``: one design at a posture for one per-joint compliance (k_o, beta_o).
- ``design_inhibited``: the stiff admittance of the inhibitor ([0117]): the same patient and
  posture with k_o x ``INHIBITED_STIFFNESS_FACTOR`` (the default law's factor,
  ``exotraj.simulation.sagittal.simulator.INHIBITED_STIFFNESS_FACTOR``) and beta_o x its square
  root,
  designed and verified like the nominal one; its DC admittance is about 1 / (3 k_o). (The
  default law now scales its viscosity by the factor itself, ``INHIBITED_VISCOSITY_FACTOR``,
  so that its stiff admittance is not faster than the nominal one; the designed pair keeps the
  square root, with which its closed-loop tests were measured.)
- ``design_stiffness_family``: one design per row of a stiffness (and viscosity) grid, for a
  protocol that schedules compliance.
- ``design_posture_schedule``: designs at the postures an exercise passes through (the
  protocol's keyframes), blended at run time by a scheduling variable computed from the
  measured joint angles (``PostureSchedule.weights``). Which postures each design holds, and
  whether the blend holds the exercise, is ``exotraj.design.sagittal.coverage``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from exotraj.arrays import read_only
from exotraj.design.extended_system import ExtendedSystem, build_extended_system
from exotraj.design.pipeline import check_design, design_controller
from exotraj.design.sagittal.responses import dc_admittance
from exotraj.design.scalings import requirements_for
from exotraj.design.verify import DesignResult
from exotraj.errors import DesignError
from exotraj.model import Exoskeleton, Robot, linearize

__all__ = [
    "INHIBITED_STIFFNESS_FACTOR",
    "DesignPoint",
    "PostureSchedule",
    "StiffnessFamily",
    "design_inhibited",
    "design_point",
    "design_posture_schedule",
    "design_stiffness_family",
    "distinct_postures",
    "scheduling_joint",
]

#: How much stiffer the inhibited admittance is [-] ([0117]); its viscosity grows by the
#: square root (module docstring).
INHIBITED_STIFFNESS_FACTOR = 3.0
#: Two keyframes closer than this in every joint are one design posture [rad] (1 degree).
SAME_POSTURE_RAD = np.radians(1.0)
#: The default device's motor lag [s]; a device file's is passed in (``docs/device.md``).
DEFAULT_MOTOR_LAG_S = Exoskeleton().motor_time_constant_s


@dataclass(frozen=True, slots=True)
class DesignPoint:
    """One verified design: the controller of ``result`` designed on ``system`` (the plant
    linearized at ``posture_rad`` [rad], k_o ``stiffness_nm_rad`` [N m/rad], beta_o
    ``viscosity_nms_rad`` [N m s/rad]); ``dc_admittance_rad_per_nm`` its achieved C_o ->
    theta at DC [rad/(N m)]; ``problems`` what ``check_design`` found (empty: verified);
    ``design_time_s`` the wall time from the posture to the verified controller [s]."""

    posture_rad: np.ndarray
    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    system: ExtendedSystem
    result: DesignResult
    dc_admittance_rad_per_nm: np.ndarray
    problems: tuple[str, ...]
    design_time_s: float

    def __post_init__(self) -> None:
        for name in (
            "posture_rad",
            "stiffness_nm_rad",
            "viscosity_nms_rad",
            "dc_admittance_rad_per_nm",
        ):
            object.__setattr__(self, name, read_only(getattr(self, name)))
        object.__setattr__(self, "problems", tuple(self.problems))

    @property
    def verified(self) -> bool:
        return not self.problems

    @property
    def controller(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The continuous controller (A, B, C, D), u = K [y_o; theta - theta_ref; theta']."""
        r = self.result
        return r.A, r.B, r.C, r.D

    @property
    def dc_error_db(self) -> np.ndarray:
        """Achieved vs desired DC admittance per joint [dB] (desired 1 / k_o)."""
        return 20 * np.log10(self.dc_admittance_rad_per_nm * self.stiffness_nm_rad)


def _per_joint(value: np.ndarray | float, name: str, n: int) -> np.ndarray:
    arr = (
        np.broadcast_to(np.asarray(value, dtype=float), (n,))
        if np.ndim(value) == 0
        else (np.asarray(value, dtype=float))
    )
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise DesignError(
            f"{name} = {np.asarray(value).tolist()!r}: expected one value or "
            f"{n} (one per joint), finite and > 0"
        )
    return arr.copy()


def design_point(
    robot: Robot,
    mass_kg: float,
    posture_rad: np.ndarray | None = None,
    stiffness_nm_rad: np.ndarray | float = 150.0,
    viscosity_nms_rad: np.ndarray | float = 30.0,
    form: str = "admittance",
    order: int = 12,
    with_nlp: bool = True,
    motor_time_constant_s: float = DEFAULT_MOTOR_LAG_S,
) -> DesignPoint:
    """The design for the patient of ``mass_kg`` [kg] in ``robot`` linearized at
    ``posture_rad`` [rad] (default standing) with the device's motor lag
    ``motor_time_constant_s`` [s], timed from the linearization on; ``with_nlp=False``: the
    balanced truncation only (``design_controller``)."""
    n = robot.nq
    k = _per_joint(stiffness_nm_rad, "stiffness_nm_rad", n)
    beta = _per_joint(viscosity_nms_rad, "viscosity_nms_rad", n)
    start = time.perf_counter()
    plant = linearize(robot, posture_rad, motor_time_constant_s)
    req = requirements_for(plant, mass_kg, robot.max_torque_nm, k, beta, form)
    system = build_extended_system(plant, req, form)
    result, _ = design_controller(system, order, with_nlp=with_nlp)
    dc = dc_admittance(system, (result.A, result.B, result.C, result.D))
    problems = check_design(result)
    if np.max(np.linalg.eigvals(result.A).real) >= 0:
        # A parallel (blended) run keeps every design's state alive, driven by the same
        # inputs while its output weight is 0: an unstable controller would grow unseen.
        problems.append("the controller itself is unstable (it cannot run in parallel)")
    return DesignPoint(
        plant.posture_rad, k, beta, system, result, dc, tuple(problems), time.perf_counter() - start
    )


def design_inhibited(
    robot: Robot,
    mass_kg: float,
    nominal: DesignPoint,
    factor: float = INHIBITED_STIFFNESS_FACTOR,
    with_nlp: bool = True,
) -> DesignPoint:
    """The inhibited design of [0117] beside ``nominal``: same patient, posture and form,
    k_o x ``factor``, beta_o x sqrt(``factor``), on the same plant (its motor lag too)."""
    if not (np.isfinite(factor) and factor > 1):
        raise DesignError(f"inhibited stiffness factor = {factor!r}: expected > 1 (stiffer)")
    return design_point(
        robot,
        mass_kg,
        nominal.posture_rad,
        nominal.stiffness_nm_rad * factor,
        nominal.viscosity_nms_rad * np.sqrt(factor),
        nominal.system.form,
        nominal.result.controller_order,
        with_nlp,
        nominal.system.plant.motor_time_constant_s,
    )


@dataclass(frozen=True, slots=True)
class StiffnessFamily:
    """One design per row of ``stiffness_grid_nm_rad`` / ``viscosity_grid_nms_rad`` (shape
    (n_designs, n_joints)) at ``posture_rad``; ``total_time_s`` the wall time of all [s]."""

    stiffness_grid_nm_rad: np.ndarray
    viscosity_grid_nms_rad: np.ndarray
    posture_rad: np.ndarray
    points: tuple[DesignPoint, ...]
    total_time_s: float

    def __post_init__(self) -> None:
        for name in ("stiffness_grid_nm_rad", "viscosity_grid_nms_rad", "posture_rad"):
            object.__setattr__(self, name, read_only(getattr(self, name)))

    @property
    def all_verified(self) -> bool:
        return all(p.verified for p in self.points)

    @property
    def max_design_time_s(self) -> float:
        return max(p.design_time_s for p in self.points)


def _grid(values: np.ndarray, name: str, n: int) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    arr = arr[:, None].repeat(n, axis=1) if arr.ndim == 1 else arr
    if arr.ndim != 2 or arr.shape[1] != n or arr.shape[0] < 1:
        raise DesignError(
            f"{name}: shape {np.shape(values)}: expected (n_designs,) or "
            f"(n_designs, {n}) (one row per design, one column per joint)"
        )
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise DesignError(f"{name} = {arr.tolist()}: expected finite values > 0")
    return arr


def design_stiffness_family(
    robot: Robot,
    mass_kg: float,
    stiffness_grid_nm_rad: np.ndarray,
    viscosity_grid_nms_rad: np.ndarray,
    posture_rad: np.ndarray | None = None,
    form: str = "admittance",
    order: int = 12,
) -> StiffnessFamily:
    """One design per row of the grids (a scalar per row means every joint) [N m/rad],
    [N m s/rad], at ``posture_rad`` [rad] (default standing)."""
    n = robot.nq
    k = _grid(stiffness_grid_nm_rad, "stiffness_grid_nm_rad", n)
    beta = _grid(viscosity_grid_nms_rad, "viscosity_grid_nms_rad", n)
    if k.shape != beta.shape:
        raise DesignError(
            f"viscosity_grid_nms_rad: shape {beta.shape}: expected the stiffness "
            f"grid's {k.shape} (one viscosity per stiffness)"
        )
    start = time.perf_counter()
    points = tuple(
        design_point(robot, mass_kg, posture_rad, k[i], beta[i], form, order)
        for i in range(k.shape[0])
    )
    posture = np.zeros(n) if posture_rad is None else np.asarray(posture_rad, dtype=float)
    return StiffnessFamily(k, beta, posture, points, time.perf_counter() - start)


def distinct_postures(keyframes_rad: np.ndarray) -> np.ndarray:
    """The keyframes (n_keyframes, n_joints) [rad] without repeats (closer than
    ``SAME_POSTURE_RAD`` in every joint to an earlier one), in order of first appearance."""
    kept: list[np.ndarray] = []
    for q in np.atleast_2d(np.asarray(keyframes_rad, dtype=float)):
        if not any(np.all(np.abs(q - p) < SAME_POSTURE_RAD) for p in kept):
            kept.append(q)
    return np.array(kept)


def scheduling_joint(postures_rad: np.ndarray) -> int:
    """The joint whose angle schedules the designs: the one whose sorted values at the design
    postures have the widest smallest gap (for sit-stand, the knee: 0, -60, -100 degrees,
    gaps 40 degrees; the hip's 0, 100, 120 have 20). DesignError if no joint separates them."""
    p = np.atleast_2d(postures_rad)
    if p.shape[0] < 2:
        raise DesignError(f"a posture schedule needs 2 or more distinct postures, got {p.shape[0]}")
    gaps = np.min(np.diff(np.sort(p, axis=0), axis=0), axis=0)
    j = int(np.argmax(gaps))
    if gaps[j] < SAME_POSTURE_RAD:
        raise DesignError(
            f"no joint separates the design postures {np.degrees(p).round(1)} deg "
            f"by {np.degrees(SAME_POSTURE_RAD):g} deg or more"
        )
    return j


@dataclass(frozen=True, slots=True)
class PostureSchedule:
    """Designs at postures, blended by the measured angle of joint ``joint_index``.

    ``points`` sorted by that angle (``node_rad``, strictly increasing). The blend weights are
    the piecewise-linear "hat" interpolation weights: at most two adjacent designs share the
    output, each weight is continuous in the angle with slope at most 1 / min gap [1/rad], and
    outside the extreme nodes the extreme design alone acts. ``inhibited``: optional stiff
    variants, one per point, in the same order. ``total_time_s``: wall time of every design.
    """

    joint_index: int
    joint_name: str
    points: tuple[DesignPoint, ...]
    inhibited: tuple[DesignPoint, ...]
    total_time_s: float

    def __post_init__(self) -> None:
        nodes = self.node_rad
        if len(nodes) < 2 or np.any(np.diff(nodes) <= 0):
            raise DesignError(
                f"PostureSchedule: node angles {nodes.tolist()} rad of "
                f"{self.joint_name}: expected 2 or more, strictly increasing"
            )
        if self.inhibited and len(self.inhibited) != len(self.points):
            raise DesignError(
                f"PostureSchedule: {len(self.inhibited)} inhibited designs for "
                f"{len(self.points)} points: expected one each or none"
            )

    @property
    def node_rad(self) -> np.ndarray:
        return np.array([p.posture_rad[self.joint_index] for p in self.points])

    @property
    def max_weight_slope_per_rad(self) -> float:
        """The largest |d weight / d angle| [1/rad]: 1 / the smallest node gap."""
        return float(1.0 / np.min(np.diff(self.node_rad)))

    def weights(self, angle_rad: float) -> np.ndarray:
        """The blend weight of each design at the scheduling angle ``angle_rad`` [rad]."""
        return hat_weights(self.node_rad, angle_rad)


def hat_weights(node_rad: np.ndarray, angle_rad: float) -> np.ndarray:
    """Piecewise-linear interpolation weights of ``angle_rad`` on the increasing ``node_rad``
    (sum 1, at most two non-zero, clipped to the end nodes)."""
    nodes = np.asarray(node_rad, dtype=float)
    weights = np.zeros(len(nodes))
    x = min(max(float(angle_rad), nodes[0]), nodes[-1])
    i = int(np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 2))
    r = (x - nodes[i]) / (nodes[i + 1] - nodes[i])
    weights[i], weights[i + 1] = 1.0 - r, r
    return weights


def design_posture_schedule(
    robot: Robot,
    mass_kg: float,
    postures_rad: np.ndarray,
    stiffness_nm_rad: np.ndarray | float,
    viscosity_nms_rad: np.ndarray | float,
    form: str = "admittance",
    order: int = 12,
    inhibited_factor: float | None = None,
    with_nlp: bool = True,
    motor_time_constant_s: float = DEFAULT_MOTOR_LAG_S,
) -> PostureSchedule:
    """One design per distinct posture of ``postures_rad`` (n, n_joints) [rad], e.g. the
    protocol's keyframes, scheduled by ``scheduling_joint``; with ``inhibited_factor`` a stiff
    variant of each (``design_inhibited``); every plant with the device's motor lag
    ``motor_time_constant_s`` [s] (``Exoskeleton.motor_time_constant_s``)."""
    start = time.perf_counter()
    postures = distinct_postures(postures_rad)
    j = scheduling_joint(postures)
    postures = postures[np.argsort(postures[:, j])]
    points = tuple(
        design_point(robot, mass_kg, q, stiffness_nm_rad, viscosity_nms_rad, form, order, with_nlp,
                     motor_time_constant_s)
        for q in postures
    )
    stiff = (
        ()
        if inhibited_factor is None
        else tuple(design_inhibited(robot, mass_kg, p, inhibited_factor, with_nlp) for p in points)
    )
    return PostureSchedule(j, robot.joint_names[j], points, stiff, time.perf_counter() - start)
