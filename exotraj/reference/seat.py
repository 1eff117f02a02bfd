"""The chair in a plan: where the seat is, the seated postures on it, and who carries what.

Seated, the patient is held by the seat (under the thighs, `exotraj.model.seat`) and the feet
together: the legs are a closed chain (feet welded to the footplate, thighs on the seat), so
the ankle and knee do not move while seated and the seat force is statically indeterminate.

- The seat: ``[seat] height_m`` (default: the patient's knee height) and ``x_m`` (default:
  where the first seated posture, fitted to that height, puts the thighs; `resolve_seat`).
- The seated postures: a keyframe on the seat (the start of a seated phase, its end, and the
  touchdown at the end of the phase before it) is fitted onto the seat (`fit_to_seat`): the
  ankle and knee are solved so that the contact point lies on the seat, the trunk keeps its
  pitch (what a therapist sees); the changes are reported as notes.
- Who carries what (the rule, in the joint NLP and the static checks): seated, the legs are
  relaxed: the NLP prices the seated ankle and knee torques instead of the seat force
  (`JointProblem.relaxed`), so the feet carry the shanks and what the feet's centre of pressure
  needs, the seat the rest. It is what a seated person does (the legs rest; the footplate's
  force sensors read about the shanks' weight) and, statically, it has a closed form:
  the seat force that zeroes the ankle and knee gravity torques (`seated_gravity_torque`).
- Seat-off (the end of a run of seated phases followed by a feet phase) and touchdown (the end
  of a feet phase followed by a seated one) are nodes where the seat carries nothing: the seat
  force is zero there, and after seat-off the feet alone carry the patient.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exotraj.errors import InfeasiblePlan
from exotraj.model import BodySegments, Exoskeleton, Robot, build_urdf, robot_from_xml
from exotraj.model.seat import SEAT_CONTACT_FRAME, Seat, knee_height_m
from exotraj.protocol import Protocol, SeatSpec, seated_phases
from exotraj.reference.foot_contact import FootBinding

__all__ = ["SEAT_FIT_LIMIT_RAD", "SEAT_LOAD_TIME_S", "SeatLayout", "SeatPlan", "fit_to_seat",
           "ramp_seat_bound", "resolve_seat", "seat_binding", "seat_layout", "seat_outputs",
           "seat_share", "seated_gravity_torque"]

#: The most a seated posture's ankle or knee may be moved onto the seat [rad] (20 deg): more
#: is no longer the posture the therapist wrote; change the seat or the posture.
SEAT_FIT_LIMIT_RAD = math.radians(20.0)
#: The fit puts the contact on the seat to this [m] (far below the URDF's 10 digits' effect).
_FIT_TOLERANCE_M = 1e-10
#: The seat loads or unloads the body's weight in about this time [s] (the NLP prices faster
#: changes): seat-off in healthy sit-to-stand takes 0.2-0.5 s from the first unloading.
SEAT_LOAD_TIME_S = 0.4
#: The joints the seat locks (from the ground up: the legs under the thighs).
_LEGS = ("ankle_pitch", "knee_pitch")


@dataclass(frozen=True, slots=True)
class SeatLayout:
    """A protocol's chair: the seat; seated: (n_phases,) True for the "seat" phases;
    on_seat: (n_keyframes,) True where the thighs are on the seat; seat_off / touchdown:
    (n_keyframes,) True at the keyframes where the patient leaves / reaches the seat."""

    seat: Seat
    seated: np.ndarray
    on_seat: np.ndarray
    seat_off: np.ndarray
    touchdown: np.ndarray


def seat_layout(protocol: Protocol, seat: Seat) -> SeatLayout:
    """The seated phases and keyframes of ``protocol`` on ``seat``."""
    seated = seated_phases([phase.support for phase in protocol.phases])
    before = np.r_[seated[0], seated]  # keyframe i ends phase i - 1 (keyframe 0: phase 0)
    after = np.r_[seated, seated[-1]]  # ... and starts phase i (the end: as it ends)
    seat_off = before & ~after
    touchdown = ~before & after
    return SeatLayout(seat, seated, before | after, seat_off, touchdown)


def _contact(robot: Robot, q: np.ndarray, data: pin.Data) -> tuple[np.ndarray, np.ndarray]:
    """The seat contact's (x, z) [m] and its Jacobian on the legs' joints (2, 2) [m/rad]."""
    frame = robot.frame_id(SEAT_CONTACT_FRAME)
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    jac = pin.getFrameJacobian(robot.model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return data.oMf[frame].translation[[0, 2]], jac[[0, 2]][:, :2]


def _fit(robot: Robot, q: np.ndarray, target: np.ndarray, height_only: bool) -> np.ndarray:
    """``q`` with the legs moved (Newton) so the contact is at ``target`` (x, z) [m] (only z
    if ``height_only``, by the knee), the trunk's pitch kept; NaN if it does not converge."""
    data = robot.model.createData()
    fitted = np.array(q, dtype=float)
    trunk = fitted.sum()
    for _ in range(30):
        point, jac = _contact(robot, fitted, data)
        error = point - target
        if height_only:
            step = np.array([0.0, error[1] / jac[1, 1]])
            error[0] = 0.0
        else:
            step = np.linalg.solve(jac, error)
        if np.max(np.abs(error)) < _FIT_TOLERANCE_M:
            fitted[2] = trunk - fitted[0] - fitted[1]
            return fitted
        fitted[:2] -= step
    return np.full_like(fitted, np.nan)


def _provisional_robot(body: BodySegments, exo: Exoskeleton, height_m: float) -> Robot:
    return robot_from_xml(build_urdf("sagittal", body, exo, Seat(height_m, 0.0)).xml, "sagittal")


def resolve_seat(protocol: Protocol, body: BodySegments, exo: Exoskeleton) -> Seat | None:
    """The seat of ``protocol`` for a patient of ``body``: None without a chair (module
    docstring for the defaults). Raises InfeasiblePlan if the first seated posture cannot
    reach the seat's height."""
    if protocol.plane != "sagittal" or (protocol.seat is None
                                        and not any(p.support == "seat" for p in protocol.phases)):
        return None
    spec = protocol.seat or SeatSpec()
    height = knee_height_m(body) if spec.height_m is None else spec.height_m
    if spec.x_m is not None:
        return Seat(height, spec.x_m)
    on_seat = seat_layout(protocol, Seat(height, 0.0)).on_seat
    if not on_seat.any():
        return Seat(height, -body.thigh.length_m)  # a chair nobody sits on: behind the heels
    robot = _provisional_robot(body, exo, height)
    first = int(np.argmax(on_seat))
    key = protocol.keyframes_rad[first]
    fitted = _fit(robot, key, np.array([0.0, height]), height_only=True)
    _check_fit(protocol, robot, first, key, fitted, Seat(height, 0.0))
    return Seat(height, float(_contact(robot, fitted, robot.model.createData())[0][0]))


def _check_fit(protocol: Protocol, robot: Robot, i: int, key: np.ndarray, fitted: np.ndarray,
               seat: Seat) -> None:
    moved = np.abs(fitted - key)
    inside = np.all((robot.lower_rad <= fitted) & (fitted <= robot.upper_rad))
    if np.all(np.isfinite(fitted)) and inside and moved[:2].max() <= SEAT_FIT_LIMIT_RAD:
        return
    where = protocol.source or protocol.name
    phase = max(i - 1, 0)
    key_path = f"phases[{phase}].{'start_posture_deg' if i == 0 else 'posture_deg'}"
    raise InfeasiblePlan(
        f"{where}: {key_path}: the seated posture cannot put the thighs on the seat (height "
        f"{seat.height_m:.3f} m{'' if seat.x_m == 0.0 else f', x {seat.x_m:+.3f} m'}) with the "
        f"ankle and knee within {math.degrees(SEAT_FIT_LIMIT_RAD):g} deg of it and inside "
        "their ranges; set [seat] height_m / x_m to the posture, or bend the knee more for a "
        "lower seat, less for a higher one")


def fit_to_seat(protocol: Protocol, robot: Robot, layout: SeatLayout | None
                ) -> tuple[Protocol, tuple[str, ...]]:
    """``protocol`` with every keyframe on the seat fitted onto ``layout.seat`` (all joints
    stated) and its seat resolved, and the notes on what moved; unchanged without a seat.
    Raises InfeasiblePlan where a posture cannot reach the seat (`SEAT_FIT_LIMIT_RAD`)."""
    if layout is None:
        return protocol, ()
    seat = layout.seat
    target = np.array([seat.x_m, seat.height_m])
    keys = protocol.keyframes_rad
    phases = list(protocol.phases)
    notes = []
    for i in np.flatnonzero(layout.on_seat):
        fitted = _fit(robot, keys[i], target, height_only=False)
        _check_fit(protocol, robot, int(i), keys[i], fitted, seat)
        pairs = tuple(zip(robot.joint_names, (float(a) for a in fitted), strict=True))
        index = max(int(i) - 1, 0)
        # at rest on the seat the ZMP is below the COG: the target of a phase that states none
        rest = float(robot.com(fitted)[0])
        phase = phases[index]
        if i == 0:
            start = rest if phase.start_zmp_target_m is None else phase.start_zmp_target_m
            phases[index] = dataclasses.replace(phase, start_posture_rad=pairs,
                                                start_zmp_target_m=start)
        else:
            event = bool(layout.seat_off[i] or layout.touchdown[i])
            zmp = rest if phase.zmp_target_m is None and not event else phase.zmp_target_m
            phases[index] = dataclasses.replace(phase, posture_rad=pairs, zmp_target_m=zmp)
        stated = {name for name, _ in (protocol.phases[index].start_posture_rad if i == 0
                                       else protocol.phases[index].posture_rad)}
        changed = [f"{name} {math.degrees(a):.1f} -> {math.degrees(b):.1f} deg"
                   for name, a, b in zip(robot.joint_names, keys[i], fitted, strict=True)
                   if name in stated and abs(a - b) > math.radians(0.05)]
        if changed:
            key = "start_posture_deg" if i == 0 else "posture_deg"
            notes.append(f"phases[{index}].{key}: the seated posture fitted to the seat (height "
                         f"{seat.height_m:.3f} m, x {seat.x_m:+.3f} m): {', '.join(changed)}")
    fitted_protocol = dataclasses.replace(protocol, phases=tuple(phases),
                                          seat=SeatSpec(seat.height_m, seat.x_m))
    return fitted_protocol, tuple(notes)


def seated_gravity_torque(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(joint torques [N m], seat force (x, y, z) [N]) holding posture ``q`` at rest on the
    seat under the relaxed-legs rule: the seat force that zeroes the ankle and knee gravity
    torques (module docstring); the hip, above the contact, keeps its gravity torque."""
    data = robot.model.createData()
    gravity = pin.computeGeneralizedGravity(robot.model, data, q)
    _, jac = _contact(robot, q, data)
    force_xz = np.linalg.solve(jac.T, gravity[:2])
    full = pin.getFrameJacobian(robot.model, data, robot.frame_id(SEAT_CONTACT_FRAME),
                                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
    force = np.array([force_xz[0], 0.0, force_xz[1]])
    return gravity - full.T @ force, force


def seat_binding(layout: SeatLayout, phase_starts_s: np.ndarray, keyframe_times_s: np.ndarray,
                 t_nodes: np.ndarray, joints: tuple[str, ...], weight_n: float
                 ) -> tuple[FootBinding, np.ndarray, np.ndarray]:
    """(the seat's contact binding, fixed joints, relaxed joints) on the NLP's nodes
    ``t_nodes`` [s]: seated, the legs held at their (fitted) keyframe angles, the contact may
    push (not at seat-off or touchdown) and the legs' torques are priced; never bound by
    position (the held legs keep the contact on the seat) nor tracked; its force loads and
    unloads the patient's ``weight_n`` [N] in about ``SEAT_LOAD_TIME_S`` and is at most
    `seat_share` of it."""
    share = seat_share(layout, keyframe_times_s, t_nodes)
    n_nodes = len(t_nodes)
    phase = np.clip(np.searchsorted(phase_starts_s, t_nodes, side="left") - 1, 0,
                    len(layout.seated) - 1)
    seated = layout.seated[phase]
    on_key = np.isclose(t_nodes[:, None], np.asarray(keyframe_times_s)[None, :], atol=1e-9)
    leaving = (on_key & (layout.seat_off | layout.touchdown)[None, :]).any(axis=1)
    contact = seated & ~leaving
    legs = np.array([name in _LEGS for name in joints])
    held = (seated | (on_key & layout.touchdown[None, :]).any(axis=1))[:, None] & legs[None, :]
    target = np.tile([layout.seat.x_m, 0.0, layout.seat.height_m], (n_nodes, 1))
    none = np.zeros((n_nodes, 3), dtype=bool)
    binding = FootBinding(SEAT_CONTACT_FRAME, target, none, contact, tracked=none,
                          friction=layout.seat.friction, lateral=False,
                          force_step_n=weight_n * (t_nodes[1] - t_nodes[0]) / SEAT_LOAD_TIME_S,
                          force_limit_n=np.where(share < 1.0, weight_n * share, np.inf))
    return binding, held, contact[:, None] & legs[None, :]


@dataclass(frozen=True, slots=True)
class SeatPlan:
    """The chair in a sampled plan: seat_force_n (n, 3): the seat's force on the thighs [N];
    feet_zmp_x_m (n,): the centre of pressure of the feet alone along x [m]; seated (n,): True
    where the patient sits (a seated phase); seat_off_s / touchdown_s: the times the patient
    leaves / reaches the seat [s]; seat: where it is."""

    seat: Seat
    seat_force_n: np.ndarray
    feet_zmp_x_m: np.ndarray
    seated: np.ndarray
    seat_off_s: tuple[float, ...]
    touchdown_s: tuple[float, ...]


def seat_outputs(robot: Robot, layout: SeatLayout | None, q: np.ndarray, v: np.ndarray,
                 a: np.ndarray, seat_force_n: np.ndarray, time_s: np.ndarray,
                 phase_starts_s: np.ndarray) -> SeatPlan | None:
    """The `SeatPlan` of a sampled plan (None without a chair), from Pinocchio alone: the
    feet's centre of pressure is the whole ground reaction (RNEA of the moving bodies and the
    welded feet's weight) less the seat's force at its contact."""
    if layout is None:
        return None
    data = robot.model.createData()
    frame = robot.frame_id(SEAT_CONTACT_FRAME)
    weight = np.array([0.0, 0.0, robot.fixed_mass_kg * 9.81])
    feet = np.empty(len(time_s))
    for k in range(len(time_s)):
        pin.rnea(robot.model, data, q[k], v[k], a[k])
        pin.forwardKinematics(robot.model, data, q[k])
        pin.updateFramePlacements(robot.model, data)
        wrench = data.oMi[1].act(data.f[1])
        force = wrench.linear + weight - seat_force_n[k]
        moment = (wrench.angular + np.cross(robot.fixed_com_m, weight)
                  - np.cross(data.oMf[frame].translation, seat_force_n[k]))
        feet[k] = -moment[1] / force[2]
    phase = np.clip(np.searchsorted(phase_starts_s, time_s, side="left") - 1, 0,
                    len(layout.seated) - 1)
    keys = np.asarray(phase_starts_s)
    return SeatPlan(layout.seat, seat_force_n, feet, layout.seated[phase],
                    tuple(float(t) for t in keys[layout.seat_off]),
                    tuple(float(t) for t in keys[layout.touchdown]))


def seat_share(layout: SeatLayout, keyframe_times_s: np.ndarray, time_s: np.ndarray
               ) -> np.ndarray:
    """(n,) the share of the weight the seat may carry at ``time_s`` [s]: 1, falling linearly
    to 0 over the last ``SEAT_LOAD_TIME_S`` before seat-off, rising from 0 at touchdown over
    the first after it (and 1 elsewhere: the feet phases have no seat force anyway)."""
    share = np.ones(len(time_s))
    keys = np.asarray(keyframe_times_s)
    for t_event in keys[layout.seat_off]:
        window = time_s <= t_event + 1e-9
        share[window] = np.minimum(share[window], np.clip(
            (t_event - time_s[window]) / SEAT_LOAD_TIME_S, 0.0, 1.0))
    for t_event in keys[layout.touchdown]:
        window = time_s >= t_event - 1e-9
        share[window] = np.minimum(share[window], np.clip(
            (time_s[window] - t_event) / SEAT_LOAD_TIME_S, 0.0, 1.0))
    return share


def ramp_seat_bound(layout: SeatLayout | None, keyframe_times_s: np.ndarray, time_s: np.ndarray,
                    lower_x_m: np.ndarray, heel_x_m: float) -> np.ndarray:
    """The combined support's back edge along x [m] at ``time_s`` [s], ramped: over the last
    ``SEAT_LOAD_TIME_S`` before seat-off it moves linearly from the seat to the heel
    ``heel_x_m``, over the first after touchdown back, so that the COG plan's ZMP (whole
    ground reaction) reaches the footplate as the seat unloads, smoothly, and leaves it as the
    seat loads. ``lower_x_m``: the unramped edge (n,) [m]; unchanged without a seat."""
    if layout is None:
        return lower_x_m
    seat_x = min(layout.seat.x_m, heel_x_m)
    share = seat_share(layout, keyframe_times_s, time_s)
    seated = np.asarray(lower_x_m) < heel_x_m
    return np.where(seated, heel_x_m + share * (seat_x - heel_x_m), lower_x_m)
