"""The main job: a protocol and a patient -> balance-aware references (``exotraj plan``).

Pipeline (sagittal plane):

1. dimension the patient + exoskeleton model (URDF -> Pinocchio -> CasADi);
2. check the protocol against the model before any solver runs (static ZMP of every keyframe
   in the support region, static torques under the motor limits, transitions the motor speeds
   allow) and say exactly what is wrong;
3. the ZMP reference: the protocol's ZMP targets joined by minimum-jerk transitions;
4. the COG reference by the bounded whole-trajectory QP on the cart-table model, the COG height
   z_c being the mean COG height along the keyframe path ([0100]-[0103]);
5. the joint references by the joint-space NLP (``joint_plan``), tracking that COG with the
   exact multibody ZMP as a hard constraint;
6. the plan sampled at the protocol's rate and re-checked with Pinocchio alone (RNEA ground
   reaction, COG), so that every reported number comes from the numeric model.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from exotraj.errors import InfeasiblePlan, ProtocolError
from exotraj.model import Exoskeleton, Patient, Robot, SymbolicModel, build_urdf, robot_from_xml
from exotraj.protocol import Protocol
from exotraj.reference.cog_plan import plan_cog_reference
from exotraj.reference.cog_reference import CogReference
from exotraj.reference.joint_plan import JointNodes, JointPlanSettings, solve_joint_nlp
from exotraj.reference.minimum_jerk import minimum_jerk, minimum_jerk_peak_speed_factor

__all__ = ["Plan", "PlanSettings", "patient_for", "plan_protocol"]

#: The re-sampled plan may cross the NLP's node-wise bounds between nodes by this much [m].
ZMP_SAMPLING_SLACK_M = 2e-3
#: A protocol ZMP target this far from its posture's static COG is reported [m].
ZMP_TARGET_NOTE_M = 5e-3


@dataclass(frozen=True, slots=True)
class PlanSettings:
    """How to plan. ``joint``: the NLP's settings; ``cog_margin_m``: the COG QP's margin."""

    joint: JointPlanSettings = field(default_factory=JointPlanSettings)
    cog_margin_m: float = 0.02


@dataclass(frozen=True, slots=True)
class Plan:
    """A planned exercise, sampled at the protocol's rate; arrays (n_samples, ...).

    angle_rad, velocity_rad_s, acceleration_rad_s2: joint references; torque_nm: the motor
    torques that realise them (inverse dynamics + joint damping); com_m: whole-body COG (x, y,
    z) [m] and zmp_m: ZMP on the floor (x, y) [m], both from Pinocchio at those references;
    cog: the COG/ZMP reference of the cart-table stage; support_m: the ZMP region along x.
    """

    protocol: Protocol
    patient: Patient
    urdf_xml: str
    robot_name: str
    time_s: np.ndarray
    joint_names: tuple[str, ...]
    angle_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray
    torque_nm: np.ndarray
    com_m: np.ndarray
    zmp_m: np.ndarray
    hip_position_m: np.ndarray
    cog: CogReference
    support_m: tuple[float, float]
    nodes: JointNodes
    timings_s: tuple[tuple[str, float], ...]
    notes: tuple[str, ...] = ()

    @property
    def zmp_margin_m(self) -> float:
        """Smallest distance of the ZMP to the edge of the support region [m] (< 0: outside)."""
        x = self.zmp_m[:, 0]
        return float(min(np.min(x - self.support_m[0]), np.min(self.support_m[1] - x)))

    @property
    def feasible(self) -> bool:
        return self.zmp_margin_m >= 0.0

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1])


def patient_for(
    protocol: Protocol, height_m: float | None = None, mass_kg: float | None = None
) -> Patient:
    """The patient: command-line values first, then the protocol's overrides, then defaults."""
    o = protocol.patient
    default = Patient()
    return Patient(
        height_m=height_m if height_m is not None else (o.height_m or default.height_m),
        mass_kg=mass_kg if mass_kg is not None else (o.mass_kg or default.mass_kg),
        sex=o.sex or default.sex,
        table=o.table or default.table,
    )


def _precheck(protocol: Protocol, robot: Robot, support: tuple[float, float]) -> None:
    """Infeasibilities that can be named before any solver runs (all at once)."""
    problems: list[str] = []
    data = robot.model.createData()
    times, keys = protocol.keyframe_times_s, protocol.keyframes_rad
    where = protocol.source or protocol.name
    for i, key in enumerate(keys):
        label = "start" if i == 0 else f"phases[{i - 1}]"
        com_x = robot.com(key, data)[0]
        if not support[0] <= com_x <= support[1]:
            problems.append(
                f"{where}: {label} posture puts the static COG (= ZMP) at x = {com_x:+.3f} m, "
                f"outside the support region {support[0]:+.2f}..{support[1]:+.2f} m"
            )
        tau = pin.computeGeneralizedGravity(robot.model, data, key)
        for name, t, limit in zip(robot.joint_names, tau, robot.max_torque_nm, strict=True):
            if abs(t) > limit:
                problems.append(
                    f"{where}: {label} posture needs {abs(t):.0f} N m at {name} "
                    f"to hold against gravity; the motors give {limit:.0f} N m"
                )
    factor = minimum_jerk_peak_speed_factor()
    for i in range(1, len(keys)):
        span = times[i] - times[i - 1]
        speed = factor * np.abs(keys[i] - keys[i - 1]) / span
        for name, s, limit in zip(robot.joint_names, speed, robot.max_speed_rad_s, strict=True):
            if s > limit:
                problems.append(
                    f"{where}: phases[{i - 1}].duration_s = {span:g} is too short "
                    f"for {name}: needs {s:.2f} rad/s, the motor allows "
                    f"{limit:.2f} rad/s (at least {span * s / limit:.2f} s)"
                )
    if problems:
        raise InfeasiblePlan("\n".join(problems))


def plan_protocol(
    protocol: Protocol,
    patient: Patient,
    exoskeleton: Exoskeleton | None = None,
    settings: PlanSettings | None = None,
) -> Plan:
    """Plan a sagittal protocol for ``patient`` (module docstring)."""
    exoskeleton = exoskeleton or Exoskeleton()
    settings = settings or PlanSettings()
    if protocol.plane != "sagittal":
        raise ProtocolError(
            [
                f"{protocol.source or protocol.name}: plane = {protocol.plane!r}: "
                "planning is implemented for the sagittal plane only so far"
            ]
        )
    timings: list[tuple[str, float]] = []
    t0 = time.perf_counter()
    urdf = build_urdf("sagittal", patient, exoskeleton)
    robot = robot_from_xml(urdf.xml, "sagittal")
    sym = SymbolicModel(robot)
    support = exoskeleton.footplate.sagittal_support_m
    _precheck(protocol, robot, support)
    timings.append(("model_s", time.perf_counter() - t0))

    rate = protocol.rate_hz
    duration = protocol.duration_s
    n_out = int(round(duration * rate)) + 1
    time_s = np.arange(n_out) / rate
    key_t, keys = protocol.keyframe_times_s, protocol.keyframes_rad

    # ZMP targets: at rest the ZMP is below the COG, so where a phase fixes the posture its
    # target is the posture's static COG; the protocol's own target is kept elsewhere.
    data = robot.model.createData()
    explicit = np.array([True] + [bool(ph.posture_rad) for ph in protocol.phases])
    targets = np.array(protocol.zmp_targets_m, dtype=float)
    notes: list[str] = []
    for i in np.flatnonzero(explicit):
        static = robot.com(keys[i], data)[0]
        if i > 0 and abs(static - targets[i]) > ZMP_TARGET_NOTE_M:
            notes.append(
                f"phases[{i - 1}]: zmp_target_m = {targets[i]:+.3f} m, but its posture "
                f"holds the COG (= ZMP at rest) at {static:+.3f} m: planned with "
                f"{static:+.3f} m"
            )
        targets[i] = static

    # ZMP reference and the cart-table COG reference, at the output rate.
    zmp_ref = minimum_jerk(key_t, targets[:, None], time_s)[0]
    path_q = minimum_jerk(key_t, keys, time_s)[0]
    z_c = float(np.mean([robot.com(q, data)[2] for q in path_q[::10]]))
    t1 = time.perf_counter()
    cog = plan_cog_reference(zmp_ref, 1.0 / rate, z_c, support, settings.cog_margin_m)
    timings.append(("cog_reference_s", time.perf_counter() - t1))

    # Joint NLP on its own grid.
    h = settings.joint.interval_s
    n_nodes = int(round(duration / h)) + 1
    t_nodes = np.arange(n_nodes) * h
    guess = minimum_jerk(key_t, keys, t_nodes)
    com_ref_nodes = np.interp(t_nodes, time_s, cog.com_m[:, 0])
    nodes = solve_joint_nlp(
        robot,
        sym,
        duration_s=duration,
        keyframe_times_s=key_t[explicit],
        keyframes_rad=keys[explicit],
        guess=guess,
        com_ref_x_m=com_ref_nodes,
        support_m=support,
        strategy=protocol.strategy,
        settings=settings.joint,
    )
    timings.append(("joint_nlp_build_s", nodes.build_time_s))
    timings.append(("joint_nlp_solve_s", nodes.solve_time_s))

    # Sample and verify with Pinocchio alone.
    t2 = time.perf_counter()
    q, v, a = nodes.sample(time_s)
    q = np.clip(q, robot.lower_rad, robot.upper_rad)  # round-off at the range edges only
    torque = np.empty_like(q)
    com = np.empty((n_out, 3))
    zmp = np.empty((n_out, 2))
    hip = np.empty((n_out, 3))
    hip_joint = robot.model.getJointId("hip_pitch")
    weight = np.array([0.0, 0.0, robot.fixed_mass_kg * 9.81])
    for k in range(n_out):
        torque[k] = pin.rnea(robot.model, data, q[k], v[k], a[k]) + robot.damping_nms_rad * v[k]
        pin.forwardKinematics(robot.model, data, q[k])
        wrench = data.oMi[1].act(data.f[1])
        force = wrench.linear + weight
        moment = wrench.angular + np.cross(robot.fixed_com_m, weight)
        zmp[k] = (-moment[1] / force[2], moment[0] / force[2])
        com[k] = robot.com(q[k], data)
        hip[k] = data.oMi[hip_joint].translation
    timings.append(("verify_s", time.perf_counter() - t2))
    plan = Plan(
        protocol,
        patient,
        urdf.xml,
        robot.name,
        time_s,
        robot.joint_names,
        q,
        v,
        a,
        torque,
        com,
        zmp,
        hip,
        cog,
        support,
        nodes,
        tuple(timings),
        tuple(notes),
    )
    if plan.zmp_margin_m < -ZMP_SAMPLING_SLACK_M:
        worst = int(np.argmax(np.maximum(support[0] - zmp[:, 0], zmp[:, 0] - support[1])))
        raise InfeasiblePlan(
            f"{protocol.source or protocol.name}: the planned ZMP leaves the "
            f"support region at t = {time_s[worst]:.3f} s "
            f"(x = {zmp[worst, 0]:+.4f} m)"
        )
    over = np.abs(torque) > robot.max_torque_nm * (1 + 1e-6)
    if np.any(over):
        k, j = np.argwhere(over)[0]
        raise InfeasiblePlan(
            f"{protocol.source or protocol.name}: {robot.joint_names[j]} needs "
            f"{abs(torque[k, j]):.0f} N m at t = {time_s[k]:.3f} s, above "
            f"its {robot.max_torque_nm[j]:.0f} N m"
        )
    return plan
