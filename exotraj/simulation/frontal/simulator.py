"""The frontal closed loop: switched dynamics + gain-scheduled controller + inhibitor.

One loop at ``STEP_S`` (1 ms): the controller runs every step (control period = 1 ms), then
one RK4 step of the plant. The floor contact of the free foot is unilateral (a rigid contact:
a compliant one stiff enough for ``PENETRATION_LIMIT_M`` would need sub-steps at 1 kHz); after
each step it is checked on the state:

- double stance: the contact is released (single stance) as soon as the vertical force the
  floor must apply to keep the foot bound is <= 0 (a floor cannot pull);
- single stance: the foot touches down when its sole reaches the floor moving down: a
  perfectly plastic impact (``FrontalDynamics.touchdown``), the contact anchored on the floor
  under the foot. The foot is bound only if the floor then pushes; if its force would pull,
  the foot stays free and only its velocity into the floor is taken
  (``FrontalDynamics.floor_impact``). The foot crosses the
  floor at most one step's travel before the impact: at the shipped landing speeds (< 5 cm/s)
  0.05 mm, within ``PENETRATION_LIMIT_M``; the anchor's drift correction lifts it back.

The controller's clearance floor (``frontal_control.CLEARANCE_M``) keeps the free foot off the
floor in single stance, so that a graze does not happen in the shipped protocols; with the
hold of ``MIN_DWELL_S`` after an early touchdown, every stay outlasts the dwell-time bound of
``frontal_switching`` unless the foot truly lands.

Equilibrium ([0076]): in single stance the COG, the capture point y_c + y_c'/omega
(omega = sqrt(g/z_c)) and the stance foot's centre of pressure must stay within the stance
foot's width; in double stance within the two feet's hull. The first sample outside ends the
run (the fall) and is reported as ``lost_at_s`` and ``lost_direction`` ("left"/"right").
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from exotraj.control.frontal.controller import FrontalController
from exotraj.control.frontal.external import ExternalFrontalLaw
from exotraj.control.frontal.inhibitor import FrontalInhibitor
from exotraj.model.frontal.dynamics import GRAVITY_M_S2, STEP_S, FrontalDynamics
from exotraj.simulation.frontal.log import FrontalLog
from exotraj.simulation.frontal.result import LIFT_HOLD_FRACTION, STANCE_CODES, FrontalResult

__all__ = [
    "LIFT_HOLD_FRACTION",
    "PENETRATION_LIMIT_M",
    "PROGRESS_STEPS",
    "STANCE_CODES",
    "FrontalInputs",
    "FrontalResult",
    "run_frontal",
]

#: The free foot never goes further below the floor than this [m] (issue 12, "honest
#: contact"): one 1 ms step of a foot landing at 10 cm/s.
PENETRATION_LIMIT_M = 1e-4


#: What the loop runs: exotraj's frontal law, or a user's ``Controller`` inside
#: ``ExternalFrontalLaw`` (both answer the loop's questions of stance and references).
FrontalLaw = FrontalController | ExternalFrontalLaw


def _zero(t: float) -> float:
    return 0.0


def _zero2(t: float) -> np.ndarray:
    return np.zeros(2)


@dataclass(frozen=True, slots=True)
class FrontalInputs:
    """What acts on the loop besides the references, as functions of time [s]:
    ankle_disturbance_nm: external torque on the stance ankle roll [N m]; patient_ankle_nm:
    the patient's stance-ankle roll torque intention from EMG [N m], input of the ankle's
    compliance (it moves the ankle reference); patient_foot_force_n: the
    patient's intended free-foot force (y, z) from EMG [N], input of the admittance;
    patient_joint_nm: the patient's muscle torque acting on the joints [N m] (nq,) or 0 (the
    frontal H-infinity design's patient, ``frontal_designed``)."""

    ankle_disturbance_nm: Callable[[float], float] = _zero
    patient_ankle_nm: Callable[[float], float] = _zero
    patient_foot_force_n: Callable[[float], np.ndarray] = _zero2
    patient_joint_nm: Callable[[float], np.ndarray | float] = _zero


def _capture_point(dyn: FrontalDynamics, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, float]:
    com = dyn.com(q)
    vel = dyn.com_velocity(q, v)
    return com, float(com[1] + vel[1] / math.sqrt(GRAVITY_M_S2 / com[2]))


#: ``progress`` is told the fraction done every this many steps (0.5 s).
PROGRESS_STEPS = 500


@dataclass(slots=True)
class _State:
    """The loop's state between samples: joints [rad, rad/s], motor torques [N m], the contact
    (double stance or not); ``accel``: the plant's (accelerations [rad/s^2], force on the free
    foot [N]) at this state and the next sample's inputs when the contact check already
    computed them (None: not yet)."""

    q: np.ndarray
    v: np.ndarray
    tau_m: np.ndarray
    double: bool
    accel: tuple[np.ndarray, np.ndarray] | None = None


def _initial_state(dyn: FrontalDynamics, controller: FrontalLaw) -> _State:
    """The plan's first sample; in double stance the free foot anchored where it stands; the
    controller primed with it."""
    ref = controller.ref
    q, v = ref.sample("q", 0.0).copy(), ref.sample("v", 0.0).copy()
    double = ref.is_double(0.0)
    if double:
        dyn.set_anchor(dyn.foot_position(q) * np.array([1.0, 1.0, 0.0]))
    tau_m = ref.sample("tau", 0.0).copy()
    controller.command(0.0, q, v, double)
    return _State(q, v, tau_m, double)


def run_frontal(
    dyn: FrontalDynamics,
    controller: FrontalLaw,
    inputs: FrontalInputs,
    *,
    inhibitor: FrontalInhibitor | None,
    exercise: str,
    scenario: str,
    duration_s: float | None = None,
    half_width_m: float = 0.05,
    ankle_stiffness_nm_rad: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> FrontalResult:
    """Simulate the closed loop from the plan's first sample (module docstring); ``progress``:
    told the fraction done (0..1) every ``PROGRESS_STEPS`` steps and at the end.

    Each sample makes four calls of the plant's dynamics: the sample's own (its ground
    reaction, and the first RK4 stage), three RK4 stages; the contact check after the step is
    the next sample's."""
    wall_start = time.perf_counter()
    duration = controller.ref.duration_s if duration_s is None else duration_s
    n_steps = int(round(duration / STEP_S))
    state = _initial_state(dyn, controller)
    log = FrontalLog(n_steps + 1, dyn.model.nv)
    switches: list[tuple[float, str]] = []
    lost: tuple[float, str] | None = None
    nq = dyn.model.nv
    external = _external(inputs, 0.0, nq)
    for k in range(n_steps + 1):
        t = k * STEP_S
        # ``external``: the same for the sample and the step after it
        support, watched, a = _log_sample(dyn, controller, inputs, inhibitor, state, log, t,
                                          half_width_m, external)
        lost = _lost_equilibrium(t, support, watched)
        if lost is not None or k == n_steps:
            break
        _step(dyn, controller, state, t, external, a)
        t_next = (k + 1) * STEP_S
        external = _external(inputs, t_next, nq)
        switch = _switch_stance(dyn, state, external)
        if switch is not None:
            switches.append((t_next, switch))
        if progress is not None and k % PROGRESS_STEPS == 0:
            progress(k / n_steps)
    if progress is not None:
        progress(1.0)
    plan = controller.ref.plan
    zmp_ref_y = np.interp(log.t[: log.n], plan.time_s, plan.cog.zmp_ref_m[:, 0])
    result = log.result(dyn, switches, lost, inhibitor is not None, exercise, scenario,
                        zmp_ref_y, time.perf_counter() - wall_start)
    return dataclasses.replace(result, planned_touchdowns_s=tuple(
        float(t) for t in controller.ref.touchdown_times_s))


def _log_sample(dyn: FrontalDynamics, controller: FrontalLaw, inputs: FrontalInputs,
                inhibitor: FrontalInhibitor | None, state: _State, log: FrontalLog,
                t: float, half_width_m: float, external: np.ndarray
                ) -> tuple[tuple[float, float], tuple[float, float, float], np.ndarray]:
    """One sample before the command: the ground reaction, the COG and capture point, the
    inhibitor and the admittance updated, everything logged; returns the support (lo, hi)
    [m], what must stay in it (COG y, capture point, centre of pressure y) [m] and the
    plant's accelerations [rad/s^2]."""
    q, v, tau_m, double, ref = state.q, state.v, state.tau_m, state.double, controller.ref
    a, force = state.accel or dyn.acceleration(q, v, tau_m + external, double)
    state.accel = None
    reaction = dyn.ground_reaction(q, v, a, force)
    com, cp = _capture_point(dyn, q, v)
    active = False
    if inhibitor is not None:
        # A passive ankle's CoP only shows the motor's lag at the lift-off, not a patient's
        # action: the inhibitor watches the lean the patient asks for instead.
        passive = controller.passive_ankle
        zmp_y = None if passive else reaction.stance_zmp_m[1]
        lean = controller.ankle_offset_rad if passive else None
        active = inhibitor.update(t, com[1], cp, double, zmp_y, lean)
    controller.ankle_override = inhibitor.ankle_gains if active and inhibitor else None
    controller.update_admittance(
        inputs.patient_foot_force_n(t),
        STEP_S,
        frozen=active,
        stiffness_factor=inhibitor.stiffness_factor if inhibitor else 1.0,
        ankle_torque_nm=inputs.patient_ankle_nm(t),
    )
    q_ref, _ = controller.references(t)
    stance_y = dyn.stance_ankle_y_m
    if double:
        lo, hi = min(stance_y, -stance_y) - half_width_m, max(stance_y, -stance_y) + half_width_m
    else:
        lo, hi = stance_y - half_width_m, stance_y + half_width_m
    foot, offset = ref.sample("foot", t), controller.foot_offset_m
    k = log.n
    log.foot_ref[k] = (foot[0], foot[1] + offset[0],
                       foot[2] + offset[1] + controller.foot_lift_m(t))
    log.t[k] = t
    log.q[k], log.v[k], log.tau[k], log.ref[k] = q, v, tau_m, q_ref
    log.stance.append("double" if double else dyn.stance)
    log.com[k], log.zmp[k], log.szmp[k], log.cp[k] = com, reaction.zmp_m, reaction.stance_zmp_m, cp
    log.foot[k], log.force[k] = reaction.foot_m, force
    log.sfz[k], log.ffz[k] = reaction.stance_fz_n, reaction.free_fz_n
    log.dist[k], log.inh[k] = inputs.ankle_disturbance_nm(t), active
    log.support[k] = lo, hi
    log.zmp_plan[k] = ref.sample("zmp", t)[:2]
    log.n = k + 1
    zmp_y = reaction.zmp_m[1] if double else reaction.stance_zmp_m[1]
    return (lo, hi), (com[1], cp, zmp_y), a


def _lost_equilibrium(t: float, support: tuple[float, float],
                      watched: tuple[float, float, float]) -> tuple[float, str] | None:
    """(t, "left" / "right") at the first of the COG, capture point or centre of pressure
    outside the support (module docstring); None while all are in."""
    lo, hi = support
    for value in watched:
        if not lo <= value <= hi:
            return t, "left" if value > hi else "right"
    return None


def _step(dyn: FrontalDynamics, controller: FrontalLaw, state: _State, t: float,
          external: np.ndarray, a_start: np.ndarray) -> None:
    """The controller's command and one RK4 step of the plant (command and the ``external``
    joint torques [N m] held over it; ``a_start`` the sample's accelerations [rad/s^2])."""
    u = controller.command(t, state.q, state.v, state.double)
    state.q, state.v, state.tau_m = dyn.step(state.q, state.v, state.tau_m, u, external,
                                             state.double, a_start=a_start)


def _switch_stance(dyn: FrontalDynamics, state: _State, external: np.ndarray) -> str | None:
    """The unilateral contact after a step, under the next sample's ``external`` torques [N m]
    (module docstring): lift-off ("double->single"), touchdown ("single->double", plastic
    impact), or None. Where it computes the bound dynamics that the next sample keeps, it
    leaves them in ``state.accel``."""
    q, v = state.q, state.v
    tau = state.tau_m + external
    if state.double:
        bound = dyn.acceleration(q, v, tau, True)
        if bound[1][2] <= 0.0:
            state.double = False
            return "double->single"
        state.accel = bound
        return None
    if dyn.foot_position(q)[2] > 0.0 or dyn.foot_velocity(q, v)[2] >= 0.0:
        return None
    anchor, v_plus = dyn.anchor_m, dyn.touchdown(q, v)
    bound = dyn.acceleration(q, v_plus, tau, True)
    if bound[1][2] <= 0.0:  # the floor would pull: the foot stays free
        dyn.set_anchor(anchor)
        state.v = dyn.floor_impact(q, v)
        return None
    state.v, state.double, state.accel = v_plus, True, bound
    return "single->double"


def _external(inputs: FrontalInputs, t: float, nq: int) -> np.ndarray:
    ext = np.zeros(nq)
    ext[0] = inputs.ankle_disturbance_nm(t)
    return ext + inputs.patient_joint_nm(t)
