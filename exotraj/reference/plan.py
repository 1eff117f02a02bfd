"""The main job: a protocol and a patient -> balance-aware references (``exotraj plan``).

Pipeline, for the sagittal and the frontal / step-machine exercises alike:

1. dimension the patient + exoskeleton model (URDF -> Pinocchio -> CasADi);
2. check the protocol against the model before any solver runs (static COG of every keyframe
   over its support, static torques within the plan's share of the motors (85 %, the rest a
   reserve for the closed loop: ``capability``), transitions the motor speeds
   allow) and say exactly what is wrong;
3. the ZMP reference: the protocol's ZMP targets joined by minimum-jerk transitions, except
   that where a phase fixes the posture its target is that posture's static COG (at rest the
   ZMP is below the COG; a differing protocol target is reported as a note);
4. the COG reference by the bounded whole-trajectory QP on the cart-table model, z_c being
   the COG height along the keyframe path, sample by sample ([0100]-[0103]), passing through
   the static
   COG of every keyframe that fixes the whole posture (else the joint NLP would have to jerk
   the COG onto the keyframe: a ZMP spike of 0.1 m at a via posture, measured);
5. the joint references by the joint-space NLP (``joint_plan``), tracking that COG with the
   exact multibody ZMP as a hard constraint; frontal: the free foot bound to its footplate in
   double stance, at its lift height in single stance;
6. the plan sampled at the protocol's rate and re-checked with Pinocchio alone (RNEA ground
   reaction, COG, torques), so that every reported number comes from the numeric model.

Frontal reading ([0067]-[0076]): in double stance the chain is closed through the bound free
foot, a one-DOF mechanism, so a double-stance keyframe fixes only the stance ankle's roll and
the closure sets the hips (the shipped "parallelogram" keyframes are a trapezoid here: the
hips are closer than the ankles).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from exotraj.errors import InfeasiblePlan
from exotraj.model import Exoskeleton, Patient, Robot, SymbolicModel
from exotraj.protocol import Protocol
from exotraj.reference.capability import planned_torque_fraction
from exotraj.reference.cog_plan import plan_cog_reference
from exotraj.reference.cog_qp_scoring import CogPlanInfeasible
from exotraj.reference.joint_plan import (
    FootBinding,
    JointPlanInfeasible,
    JointPlanSettings,
    JointProblem,
    solve_joint_nlp,
)
from exotraj.reference.layout import PlanLayout, build_plan_robot
from exotraj.reference.minimum_jerk import minimum_jerk
from exotraj.reference.plan_failures import (
    MotorShare,
    explain_cog_failure,
    explain_joint_failure,
    explain_torque_excess,
    phase_at,
)
from exotraj.reference.plan_result import ZMP_SAMPLING_SLACK_M, Plan
from exotraj.reference.precheck import (
    PrecheckProblem,
    precheck_error,
    precheck_keyframes,
    precheck_speeds,
)

__all__ = ["ZMP_SAMPLING_SLACK_M", "Plan", "PlanSettings", "patient_for", "plan_protocol",
           "precheck_plan"]

#: A protocol ZMP target this far from its posture's static COG is reported [m].
ZMP_TARGET_NOTE_M = 5e-3


@dataclass(frozen=True, slots=True)
class PlanSettings:
    """How to plan. ``joint``: the NLP's settings; ``cog_margin_m``: the COG QP's margin [m];
    ``frontal_interval_s``: the NLP grid of the frontal exercises [s] (coarser than the
    sagittal one: 5 joints and a contact force per node; 0.04 s gave the same ZMP margin to
    0.2 mm as 0.02 s on weight_shift, in a third of the time). Either grid is refined, if
    needed, so that every keyframe falls on a node. ``passive_stance_ankle``: frontal single
    stance with a passive stance ankle roll ([0074]): its torque bound to zero at the NLP's
    single-stance nodes (``JointPlanSettings.passive_torque_band_nm``) and the free foot
    unloaded at the lift-off node; on by default, as the frontal loop's default passive ankle
    (``frontal_scenarios.DEFAULT_ANKLE``); off: the plan of ``--ankle actuated``.
    ``frontal_reserve_nm_per_kg``: a frontal plan's further torque reserve per kg of the
    patient [N m/kg] (``capability.planned_torque_fraction``; 0: none)."""

    joint: JointPlanSettings = field(default_factory=JointPlanSettings)
    cog_margin_m: float = 0.02
    frontal_interval_s: float = 0.04
    passive_stance_ankle: bool = True
    frontal_reserve_nm_per_kg: float = 0.0


#: Grid steps tried, largest first [s]: each divides common phase durations (0.5 s, 1.5 s, ...).
_GRID_STEPS_S = (0.05, 0.04, 0.025, 0.02, 0.0125, 0.01, 0.005)


def _grid_interval(preferred_s: float, keyframe_times_s: np.ndarray, rate_hz: float) -> float:
    """The largest step up to 1.25 x ``preferred_s`` that puts every keyframe on a node [s]."""
    for h in (step for step in _GRID_STEPS_S if step <= 1.25 * preferred_s):
        ratios = np.asarray(keyframe_times_s) / h
        if np.all(np.abs(ratios - np.round(ratios)) < 1e-6):
            return h
    return 1.0 / rate_hz


def patient_for(protocol: Protocol, height_m: float | None = None,
                mass_kg: float | None = None) -> Patient:
    """The patient: command-line values first, then the protocol's overrides, then defaults."""
    o = protocol.patient
    default = Patient()
    return Patient(
        height_m=height_m if height_m is not None else (o.height_m or default.height_m),
        mass_kg=mass_kg if mass_kg is not None else (o.mass_kg or default.mass_kg),
        sex=o.sex or default.sex,
        table=o.table or default.table,
    )


def precheck_plan(protocol: Protocol, robot: Robot, layout: PlanLayout,
                  settings: PlanSettings | None = None, patient: Patient | None = None
                  ) -> tuple[PrecheckProblem, ...]:
    """The static pre-check problems of planning ``protocol`` on ``robot`` (its ``layout``,
    `build_plan_robot`) with ``settings`` (``exotraj.reference.precheck``) for ``patient``
    (whose mass the torques are also given per kg of; default `patient_for(protocol)`): ()
    if none. No solver runs; `plan_protocol` raises them as one InfeasiblePlan before its
    solvers."""
    mass_kg = (patient or patient_for(protocol)).mass_kg
    settings = _with_reserve(settings or PlanSettings(), protocol.plane, mass_kg, robot)
    return (precheck_keyframes(protocol, robot, layout, cog_margin_m=settings.cog_margin_m,
                               zmp_margin_m=settings.joint.zmp_margin_m, mass_kg=mass_kg,
                               torque_fraction=settings.joint.torque_fraction)
            + precheck_speeds(protocol, robot))


def _with_reserve(settings: PlanSettings, plane: str, mass_kg: float, robot: Robot
                  ) -> PlanSettings:
    """``settings`` with the share of the motors a plan of ``plane`` may use for ``mass_kg``
    [kg] (``capability.planned_torque_fraction``)."""
    fraction = planned_torque_fraction(plane, mass_kg, robot.max_torque_nm,
                                       settings.joint.torque_fraction,
                                       settings.frontal_reserve_nm_per_kg)
    return dataclasses.replace(settings, joint=dataclasses.replace(
        settings.joint, torque_fraction=fraction))


def _per_sample(values_per_phase: np.ndarray, phase_starts: np.ndarray, t: np.ndarray
                ) -> np.ndarray:
    """A per-phase value at each time (a phase owns (start, end]; t = 0 the first phase)."""
    index = np.clip(np.searchsorted(phase_starts, t, side="left") - 1, 0,
                    len(values_per_phase) - 1)
    return values_per_phase[index]


def plan_protocol(protocol: Protocol, patient: Patient, exoskeleton: Exoskeleton | None = None,
                  settings: PlanSettings | None = None) -> Plan:
    """Plan ``protocol`` for ``patient`` (module docstring)."""
    exo = exoskeleton or Exoskeleton()
    settings = settings or PlanSettings()
    timings: list[tuple[str, float]] = []
    t0 = time.perf_counter()
    layout, urdf, robot = build_plan_robot(protocol, patient, exo)
    problems = precheck_plan(protocol, robot, layout, settings, patient)
    settings = _with_reserve(settings, protocol.plane, patient.mass_kg, robot)
    if problems:
        raise precheck_error(problems)
    sym = SymbolicModel(robot)
    timings.append(("model_s", time.perf_counter() - t0))

    rate, duration = protocol.rate_hz, protocol.duration_s
    n_out = int(round(duration * rate)) + 1
    time_s = np.arange(n_out) / rate
    key_t, keys = protocol.keyframe_times_s, protocol.keyframes_rad
    phase_starts = np.asarray(protocol.keyframe_times_s)
    axis = layout.axis

    joints = robot.joint_names
    mask = _keyframe_mask(protocol, layout, joints)
    data = robot.model.createData()
    targets, notes = _zmp_targets(protocol, robot, axis)

    region = _per_sample(layout.regions, phase_starts, time_s)
    lower = region[:, [0, 2]]
    upper = region[:, [1, 3]]
    zmp_ref = minimum_jerk(key_t, targets[:, None], time_s)[0]
    path_q = minimum_jerk(key_t, keys, time_s)[0]
    # The cart-table's COG height follows the keyframe path (sit-to-stand: ~0.6 to ~0.95 m).
    z_c = np.array([robot.com(q, data)[2] for q in path_q])
    t1 = time.perf_counter()
    # Where a keyframe fixes the whole posture, the COG must pass through its position.
    inner = [i for i in range(1, len(keys) - 1) if mask[i].all()]
    waypoints = tuple(int(round(key_t[i] * rate)) for i in inner)
    com_waypoints = np.array([[robot.com(keys[i], data)[axis]] for i in inner]).reshape(-1, 1)
    try:
        cog = plan_cog_reference(zmp_ref, 1.0 / rate, z_c, lower[:, [axis]], upper[:, [axis]],
                                 settings.cog_margin_m, waypoints, com_waypoints)
    except CogPlanInfeasible as err:  # the solver's words become its detail
        raise explain_cog_failure(err, protocol, settings.cog_margin_m, zmp_ref,
                                  lower[:, [axis]], upper[:, [axis]], 1.0 / rate) from err
    timings.append(("cog_reference_s", time.perf_counter() - t1))

    motors = MotorShare(robot.joint_names, robot.max_torque_nm, patient.mass_kg,
                        settings.joint.torque_fraction)
    problem, joint_settings = _joint_problem(protocol, layout, robot, settings, mask, time_s,
                                             cog.com_m[:, 0])
    try:
        nodes = solve_joint_nlp(robot, sym, problem, joint_settings)
    except JointPlanInfeasible as err:
        raise explain_joint_failure(err, protocol, joint_settings.zmp_margin_m,
                                    motors) from err
    timings += [("joint_nlp_build_s", nodes.build_time_s),
                ("joint_nlp_solve_s", nodes.solve_time_s)]

    t2 = time.perf_counter()
    q, v, a = nodes.sample(time_s)
    q = np.clip(q, robot.lower_rad, robot.upper_rad)  # round-off at the range edges only
    contact = nodes.sample_contact_force(time_s)
    arrays = _verify(robot, q, v, a, contact, layout.free_foot)
    timings.append(("verify_s", time.perf_counter() - t2))
    plan = Plan(protocol, patient, urdf.xml, robot.name, time_s, joints, q, v, a,
                arrays["torque"], arrays["com"], arrays["zmp"], arrays["hip"],
                arrays["pelvis_attitude"], arrays["foot"], contact,
                _per_sample(layout.double, phase_starts, time_s), cog, lower, upper, nodes,
                tuple(timings), tuple(notes))
    _postcheck(plan, motors)
    return plan


def _joint_problem(protocol: Protocol, layout: PlanLayout, robot: Robot, settings: PlanSettings,
                   mask: np.ndarray, time_s: np.ndarray, com_ref_m: np.ndarray
                   ) -> tuple[JointProblem, JointPlanSettings]:
    """The joint NLP on its own grid (``_grid_interval``): keyframes, the minimum-jerk path,
    the COG reference ``com_ref_m`` [m] on ``time_s`` [s], the support, the equilibrium
    strategy's loose joints, and the free foot's binding (frontal)."""
    axis, key_t, keys = layout.axis, protocol.keyframe_times_s, protocol.keyframes_rad
    joints = robot.joint_names
    preferred = settings.joint.interval_s if axis == 0 else settings.frontal_interval_s
    h = _grid_interval(preferred, key_t, protocol.rate_hz)
    n_nodes = int(round(protocol.duration_s / h)) + 1
    t_nodes = np.arange(n_nodes) * h
    foot, fixed, passive = _free_foot(protocol, layout, joints, t_nodes,
                                      settings.passive_stance_ankle)
    kind = "pitch" if axis == 0 else "roll"
    loose = np.array([protocol.strategy in j and kind in j for j in joints])
    problem = JointProblem(
        duration_s=protocol.duration_s, key_nodes=np.round(key_t / h).astype(int),
        key_mask=mask, key_rad=np.asarray(keys), path=minimum_jerk(key_t, keys, t_nodes),
        com_axis=axis, com_ref_m=np.interp(t_nodes, time_s, com_ref_m),
        support_x_m=layout.stance_region[:2],
        support_y_m=None if axis == 0 else layout.stance_region[2:], loose=loose, foot=foot,
        fixed=fixed, passive=passive)
    return problem, dataclasses.replace(settings.joint, interval_s=h)


def _keyframe_mask(protocol: Protocol, layout: PlanLayout, joints: tuple[str, ...]) -> np.ndarray:
    """Which joints each keyframe states, (n_keyframes, n_joints): the start in full, then what
    each phase's posture names; in double stance only the stance ankle roll (``joints[0]``)."""
    mask = np.zeros(protocol.keyframes_rad.shape, dtype=bool)
    mask[0] = True
    for i, phase in enumerate(protocol.phases):
        named = {name for name, _ in phase.posture_rad}
        if layout.double[i]:
            named &= {joints[0]}
        mask[i + 1] = [j in named for j in joints]
    return mask


def _zmp_targets(protocol: Protocol, robot: Robot, axis: int) -> tuple[np.ndarray, list[str]]:
    """The keyframes' ZMP targets [m] along ``axis`` and the notes on them: a fully stated
    posture at rest fixes the ZMP below its static COG (a differing protocol value is noted)."""
    data = robot.model.createData()
    keys = protocol.keyframes_rad
    targets = np.array(protocol.zmp_targets_m, dtype=float)
    notes: list[str] = []
    for i in range(len(keys)):
        stated = i == 0 or bool(protocol.phases[i - 1].posture_rad)
        if not stated:
            continue
        static = robot.com(keys[i], data)[axis]
        if i > 0 and abs(static - targets[i]) > ZMP_TARGET_NOTE_M:
            notes.append(f"phases[{i - 1}]: the ZMP target {targets[i]:+.3f} m differs from its "
                         f"posture's static COG {static:+.3f} m: planned with {static:+.3f} m")
        targets[i] = static
    return targets, notes


def _free_foot(protocol: Protocol, layout: PlanLayout, joints: tuple[str, ...], t_nodes: np.ndarray,
               passive_stance_ankle: bool
               ) -> tuple[FootBinding | None, np.ndarray | None, np.ndarray | None]:
    """(foot binding, fixed joints, passive joints) on the NLP's nodes ``t_nodes`` [s]; all
    None without a free foot (sagittal). The free foot is bound to its footplate in double
    stance and to its lift height in single stance; its x is held through the free leg's
    sagittal joints (fixed in double stance), y and z are bound."""
    if layout.free_foot is None:
        return None, None, None
    key_t = protocol.keyframe_times_s
    n_nodes = len(t_nodes)
    lift = minimum_jerk(key_t, protocol.foot_lifts_m[:, None], t_nodes)[0][:, 0]
    double_nodes = _per_sample(layout.double, np.asarray(key_t), t_nodes)
    target = np.column_stack([np.zeros(n_nodes), np.full(n_nodes, layout.free_ankle_y_m),
                              np.where(double_nodes, 0.0, lift)])
    bound = np.column_stack([np.zeros(n_nodes, bool), np.ones(n_nodes, bool),
                             np.ones(n_nodes, bool)])
    sagittal = np.array(["pitch" in j for j in joints])
    fixed = double_nodes[:, None] & sagittal[None, :]
    contact = double_nodes.copy()
    passive = None
    if passive_stance_ankle:  # joints[0]: the stance ankle roll
        # The lift-off node too: the foot is unloaded there (no contact force), so the
        # ankle torque is continuous into single stance.
        liftoff = np.r_[double_nodes[:-1] & ~double_nodes[1:], False]
        contact &= ~liftoff
        passive = ~contact[:, None] & (np.arange(len(joints)) == 0)[None, :]
    return FootBinding(layout.free_foot, target, bound, contact), fixed, passive


def _verify(robot: Robot, q: np.ndarray, v: np.ndarray, a: np.ndarray, contact: np.ndarray,
            free_foot: str | None) -> dict[str, np.ndarray]:
    """Torques, COG, ZMP, hip and free-foot positions from Pinocchio alone."""
    n_out = q.shape[0]
    data = robot.model.createData()
    out = {"torque": np.empty_like(q), "com": np.empty((n_out, 3)), "zmp": np.empty((n_out, 2)),
           "hip": np.zeros((n_out, 3)), "foot": np.zeros((n_out, 3)),
           "pelvis_attitude": np.zeros((n_out, 2))}
    # The pelvis: the hip joint (sagittal) or the stance hip (frontal, the "pelvis" link).
    hip_joint = (robot.model.getJointId("hip_pitch") if "hip_pitch" in robot.joint_names
                 else robot.model.frames[robot.frame_id("pelvis")].parentJoint)
    foot_id = robot.frame_id(free_foot) if free_foot else None
    weight = np.array([0.0, 0.0, robot.fixed_mass_kg * 9.81])
    for k in range(n_out):
        tau = pin.rnea(robot.model, data, q[k], v[k], a[k]) + robot.damping_nms_rad * v[k]
        pin.forwardKinematics(robot.model, data, q[k])
        if foot_id is not None:
            pin.computeJointJacobians(robot.model, data, q[k])
            pin.updateFramePlacements(robot.model, data)
            jac = pin.getFrameJacobian(robot.model, data, foot_id,
                                       pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
            tau = tau - jac.T @ contact[k]
            out["foot"][k] = data.oMf[foot_id].translation
        out["torque"][k] = tau
        wrench = data.oMi[1].act(data.f[1])
        force = wrench.linear + weight
        moment = wrench.angular + np.cross(robot.fixed_com_m, weight)
        out["zmp"][k] = (-moment[1] / force[2], moment[0] / force[2])
        out["com"][k] = robot.com(q[k], data)
        out["hip"][k] = data.oMi[hip_joint].translation
        rot = data.oMi[hip_joint].rotation
        out["pelvis_attitude"][k] = (np.arctan2(rot[0, 2], rot[2, 2]),
                                     np.arctan2(rot[2, 1], rot[1, 1]))
    return out


def _postcheck(plan: Plan, motors: MotorShare) -> None:
    protocol = plan.protocol
    where = protocol.source or protocol.name

    def phase(k: int) -> str:  # "phases[i] 'label'" of sample k
        i = phase_at(protocol, float(plan.time_s[k]))
        label = protocol.phases[i].label
        return f"phases[{i}]" + (f" '{label}'" if label else "")

    excess = np.maximum(plan.support_lower_m - plan.zmp_m, plan.zmp_m - plan.support_upper_m)
    if excess.max() > ZMP_SAMPLING_SLACK_M:
        k, axis = np.unravel_index(int(np.argmax(excess)), excess.shape)
        raise InfeasiblePlan(f"{where}: {phase(int(k))} (t = {plan.time_s[k]:.3f} s): the planned "
                             f"ZMP leaves the support region ({'xy'[axis]} = "
                             f"{plan.zmp_m[k, axis]:+.4f} m); make the phase slower")
    over = explain_torque_excess(protocol, plan.time_s, plan.torque_nm, motors)
    if over is not None:
        raise over
