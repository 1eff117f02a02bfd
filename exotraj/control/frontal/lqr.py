"""Single-stance controller design ([0070]-[0074], [0080]): linear model, controllability, LQR
with the hips' local velocity loop, and its schedule along the plan.

**Linear model**: the single-stance chain linearized at a posture q0 (mass matrix, gravity
stiffness dg/dq, joint damping); for the ``vertical`` binding of the step machine in the
null-space coordinates of the guide (q = q0 + N z). Inputs: the ``actuated`` joints' torques;
with the stance ankle passive ([0074]) these are the hips (and, step machine, the free hip
pitch and knee).

**Controllability** ([0074]: "controllable by the hips"): the rank of [B, AB, ...] and the
finite-horizon controllability Gramian W(T) = int_0^T e^{At} B B^T e^{A't} dt (the open loop
is unstable, so the infinite-horizon Gramian does not exist), in Bryson-scaled units (states
by 0.02 rad / 0.3 rad/s, inputs by 40 N m: ``GRAMIAN_SCALES``):
1 / sigma_min(W) is the input energy, in (40 N m)^2 s, that the hardest unit-scaled state
costs to reach in T. The linear model, the rank test and the Gramian (Van Loan's block
exponential) are those of ``model.frontal.plant``, re-exported here.

**Cascade** ([0080]): every actuated joint has a LOCAL velocity loop
tau_i = tau_ff,i + k_v,i (v_cmd,i - v_i), k_v,i = ``VELOCITY_LOOP_BANDWIDTH_RAD_S`` * M_ii(q0)
(the joint's own inertia, the others locked: the local loop's pole is at -30 rad/s). The outer
loop commands the velocities v_cmd = v_ref - K_o x, x = (q - q_ref, v - v_ref). K_o is an LQR
on the plant with the local loops closed, x' = (A - B K_v S) x + B K_v w, with the motor
torque u = K_v (w - S x) penalised exactly (the cross term of the Riccati equation), so the
cascade realises the torque-optimal LQR: its total gain K_v (K_o + S) equals the LQR designed
directly on the torques (tested). Why 30 rad/s: a decade above the slowest closed-loop poles
that carry the balance (a few rad/s, the passive-ankle pendulum sqrt(g/z_c) ~ 3.4 rad/s), and
a factor 3.3 below the motors' 100 rad/s lag (17 deg of phase lag at the loop's crossover).

**Latency margin**: the LQR sees neither the motors' lag nor the control period, so its rate
and torque scales (``LQR_RATE_SCALE_RAD_S`` 0.6 rad/s, ``LQR_TORQUE_SCALE_NM`` 20 N m) are
chosen so that every design's sampled loop with the motor lag stays stable with the command
up to ``delay_margin.LATENCY_MARGIN_CYCLES`` (3) cycles late: the free leg's light segments
otherwise get poles of several hundred rad/s that a 2 ms late command drives unstable
(``delay_margin``: the numbers before and after).

**Passive ankle: hold or lean** ([0074]): a torque d on the passive stance ankle (the
patient's EMG, the bell of Fig. 14-18) is balanced either by the hips holding the posture,
paying d through the body's reactions, or by a lean, gravity paying it (a COG moved by
d / (m g): 15 / 11 / 8 mm for the 10 N m bell and 1.55 m / 50 kg, 1.75 m / 75 kg, 1.95 m /
110 kg). Holding needs torque beyond what the hips statically carry; leaning needs joint
range (leaning everywhere, 1.55 m / 50 kg weight_shift lift_push and foot_move_push left a
joint's range after the bell).
- On the vertical guide of the step machine (3-DOF binding) holding is out of reach: the
  guide holds the free foot sideways only 2.4-4.0 cm above the stance ankle's roll axis (J_y
  of the foot w.r.t. the ankle roll at the 0.1 m lift: -0.040 / -0.032 / -0.024 m), so
  holding against d costs the free hip |J_y,free hip / J_y,ankle| d: 18 / 26 / 38 N m per
  N m, 181 / 255 / 378 N m for the bell (motor limit 200 N m): the LQR always leans.
- On the free binding it leans where the hips have little reserve left: the 1.95 m / 110 kg
  stance hip carries 172 N m static with the foot moved 4 cm outward at the 0.1 m lift
  (step_machine foot_move_push), and the holding LQR took it to the 200 N m limit with the
  EMG noise (its bell and noise response take 25-30 N m). ``lean_fraction``: from holding
  below a static load of 0.6 of the motor limit (a reserve of 80 N m, over twice that
  response) to leaning above 0.85 (30 N m), smoothstep between (``PASSIVE_LEAN_LOAD_RANGE``;
  the 110 kg step_machine hold: 156 N m, 0.78, lean 0.8; the default patient's holds: 0).
Leaning: angle scale ``PASSIVE_LQR_ANGLE_SCALE_RAD`` (the lean is allowed), torque scale
``PASSIVE_LQR_TORQUE_SCALE_NM``; measured in the module docstring of
``frontal_scenarios`` (``bryson_scales``).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from exotraj.control.frontal.reference import FrontalReference
from exotraj.errors import DesignError
from exotraj.model.frontal.dynamics import FrontalDynamics
from exotraj.model.frontal.plant import (
    GRAMIAN_HORIZON_S,
    RANK_TOLERANCE,
    controllability_gramian,
    linear_single_stance,
)
from exotraj.model.frontal.plant import ChainControllability as Controllability
from exotraj.model.frontal.plant import single_stance_controllability as plant_controllability

__all__ = [
    "GRAMIAN_HORIZON_S",
    "GRAMIAN_SCALES",
    "LQR_ANGLE_SCALE_RAD",
    "LQR_FOOT_SCALE_M",
    "LQR_RATE_SCALE_RAD_S",
    "LQR_TORQUE_SCALE_NM",
    "PASSIVE_LEAN_LOAD_RANGE",
    "PASSIVE_LQR_ANGLE_SCALE_RAD",
    "PASSIVE_LQR_TORQUE_SCALE_NM",
    "RANK_TOLERANCE",
    "SCHEDULE_SPACING_S",
    "VELOCITY_LOOP_BANDWIDTH_RAD_S",
    "Controllability",
    "SingleStanceDesign",
    "ankle_gain",
    "bryson_scales",
    "controllability_gramian",
    "design_single_stance",
    "foot_gain",
    "lean_fraction",
    "linear_single_stance",
    "schedule_single_stance",
    "single_stance_controllability",
]

#: LQR weights: the error scales that cost one unit: joint angle [rad], rate [rad/s], motor
#: torque [N m] (Bryson's rule; rate and torque set for the latency margin, module docstring).
LQR_ANGLE_SCALE_RAD = 0.02
LQR_RATE_SCALE_RAD_S = 0.6
LQR_TORQUE_SCALE_NM = 20.0
#: The controllability Gramian's units (module docstring): angle [rad], rate [rad/s], torque
#: [N m]. A measure of the plant, not of the law's cost: the LQR's first scales, kept when the
#: LQR's rate and torque scales were set for the latency margin.
GRAMIAN_SCALES = (0.02, 0.3, 40.0)
#: Passive stance ankle: angle [rad] and torque [N m] scales (module docstring: lean rather
#: than hold the posture against a torque on the ankle).
PASSIVE_LQR_ANGLE_SCALE_RAD = 0.05
PASSIVE_LQR_TORQUE_SCALE_NM = 30.0
#: Free binding: the hips' static load |g_i| / tau_max,i over which the passive-ankle LQR goes
#: from holding (``LQR_*``) to leaning (``PASSIVE_LQR_*``) [-] (module docstring).
PASSIVE_LEAN_LOAD_RANGE = (0.6, 0.85)
#: ... and the free foot's y, z position error [m] (the admittance outputs of [0078]).
LQR_FOOT_SCALE_M = 0.005
#: Spacing of the single-stance LQR designs along the plan [s].
SCHEDULE_SPACING_S = 0.1
#: Bandwidth of each joint's local velocity loop [rad/s] (module docstring).
VELOCITY_LOOP_BANDWIDTH_RAD_S = 30.0


@dataclass(frozen=True, slots=True)
class SingleStanceDesign:
    """The single-stance cascade. actuated: joint indices; velocity_gain: (n_act,) the local
    loops' k_v [N m s/rad]; outer_gain: (n_act, 2 nq) K_o on (q - q_ref, v - v_ref)
    [1/s], [-]; gain: the total torque gain K_v (K_o + S) [N m/rad], [N m s/rad];
    posture_rad: linearization point; a, b, basis: the linearized (reduced) model;
    closed_loop_poles [1/s]; foot_gain: dq/d(yz) [rad/m]; ankle_gain: dq/d(ankle roll) with
    the free foot's y, z kept (``ankle_gain``) [-]."""

    gain: np.ndarray
    actuated: np.ndarray
    posture_rad: np.ndarray
    a: np.ndarray
    b: np.ndarray
    basis: np.ndarray
    closed_loop_poles: np.ndarray
    foot_gain: np.ndarray
    velocity_gain: np.ndarray
    outer_gain: np.ndarray
    ankle_gain: np.ndarray

    def __post_init__(self) -> None:
        for name in self.__slots__:  # read-only: a schedule is shared by the runs of a plan
            value = getattr(self, name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)

    def torque(
        self, tau_ff: np.ndarray, x: np.ndarray, velocity: np.ndarray, velocity_ref: np.ndarray,
        actuated: slice | np.ndarray | None = None,
    ) -> np.ndarray:
        """The actuated joints' torques [N m]: the outer loop's velocity command
        v_cmd = v_ref - K_o x, then the local loops tau_ff + k_v (v_cmd - v); ``actuated``:
        the same joints as ``actuated`` as a slice, if they are contiguous (the loop's)."""
        act = self.actuated if actuated is None else actuated
        command = velocity_ref[act] - self.outer_gain @ x
        return tau_ff[act] + self.velocity_gain * (command - velocity[act])


def single_stance_controllability(
    dyn: FrontalDynamics,
    q0: np.ndarray,
    actuated: np.ndarray,
    horizon_s: float = GRAMIAN_HORIZON_S,
) -> Controllability:
    """[0074]: controllability of the linearized single stance with only the ``actuated``
    joints as inputs (the stance ankle passive), the Gramian in the Bryson-scaled units of
    ``GRAMIAN_SCALES`` (module docstring; computed by ``model.frontal.plant``)."""
    return plant_controllability(dyn, q0, actuated, GRAMIAN_SCALES, horizon_s)


def lean_fraction(dyn: FrontalDynamics, q0: np.ndarray, actuated: np.ndarray) -> float:
    """How far the passive-ankle LQR leans rather than holds at ``q0`` [0..1] (module
    docstring): 1 on the vertical guide; on the free binding 0 while the hips' largest static
    load |g_i(q0)| / tau_max,i is below ``PASSIVE_LEAN_LOAD_RANGE[0]``, 1 above its second
    value, smoothstep between; 0 with the ankle actuated."""
    if 0 in np.asarray(actuated):
        return 0.0
    if dyn.binding == "vertical":
        return 1.0
    gravity = pin.computeGeneralizedGravity(dyn.model, dyn.data, q0)
    load = float(np.max(np.abs(gravity[1:3]) / np.asarray(dyn.tau_max)[1:3]))
    lo, hi = PASSIVE_LEAN_LOAD_RANGE
    x = min(max((load - lo) / (hi - lo), 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def bryson_scales(
    dyn: FrontalDynamics, actuated: np.ndarray, q0: np.ndarray
) -> tuple[float, float, float]:
    """(angle [rad], rate [rad/s], torque [N m]) scales of the LQR at ``q0``: the ``LQR_*``
    ones blended towards the ``PASSIVE_LQR_*`` ones by ``lean_fraction``."""
    lean = lean_fraction(dyn, q0, actuated)
    angle = LQR_ANGLE_SCALE_RAD + lean * (PASSIVE_LQR_ANGLE_SCALE_RAD - LQR_ANGLE_SCALE_RAD)
    torque = LQR_TORQUE_SCALE_NM + lean * (PASSIVE_LQR_TORQUE_SCALE_NM - LQR_TORQUE_SCALE_NM)
    return angle, LQR_RATE_SCALE_RAD_S, torque


def _velocity_gains(dyn: FrontalDynamics, q0: np.ndarray, actuated: np.ndarray) -> np.ndarray:
    mass = pin.crba(dyn.model, dyn.data, q0)
    return VELOCITY_LOOP_BANDWIDTH_RAD_S * np.diag(mass)[actuated]


def design_single_stance(
    dyn: FrontalDynamics, q0: np.ndarray, actuated: np.ndarray | None = None
) -> SingleStanceDesign:
    """The single-stance cascade at ``q0`` (module docstring); default inputs: all but the
    stance ankle (passive)."""
    act = np.arange(1, dyn.model.nv) if actuated is None else np.asarray(actuated)
    a, b, basis = linear_single_stance(dyn, q0, act)
    nz = basis.shape[1]
    angle, rate, torque = bryson_scales(dyn, act, q0)
    q_w = np.diag([1.0 / angle**2] * nz + [1.0 / rate**2] * nz)
    c_foot = dyn.foot_jacobian(q0)[1:3] @ basis
    q_w[:nz, :nz] += c_foot.T @ c_foot / LQR_FOOT_SCALE_M**2
    r_w = np.eye(len(act)) / torque**2
    # The local loops closed: u = K_v (w - S x), S picks the actuated joints' velocities.
    k_v = _velocity_gains(dyn, q0, act)
    s_v = np.zeros((len(act), 2 * nz))
    s_v[:, nz:] = basis[act]
    a_in = a - b @ (k_v[:, None] * s_v)
    b_in = b * k_v[None, :]
    # Cost x'Qx + u'Ru with u = K_v w - K_v S x: cross term and input weight in w.
    r_in = k_v[:, None] * r_w * k_v[None, :]
    q_in = q_w + s_v.T @ r_in @ s_v
    n_in = -s_v.T @ r_in
    try:
        p = scipy.linalg.solve_continuous_are(a_in, b_in, q_in, r_in, s=n_in)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise DesignError(f"single-stance LQR at {np.round(q0, 3)} rad: {err}") from err
    k_o = np.linalg.solve(r_in, b_in.T @ p + n_in.T)
    poles = np.linalg.eigvals(a_in - b_in @ k_o)
    if not np.all(poles.real < 0):
        raise DesignError(f"single-stance LQR is not stabilising: poles {poles}")
    pinv = np.linalg.pinv(basis)
    to_joint = scipy.linalg.block_diag(pinv, pinv)
    outer = k_o @ to_joint
    total = k_v[:, None] * (k_o + s_v) @ to_joint
    return SingleStanceDesign(
        total,
        act,
        np.array(q0),
        a,
        b,
        basis,
        poles,
        foot_gain(dyn, q0),
        k_v,
        outer,
        ankle_gain(dyn, q0),
    )


def ankle_gain(dyn: FrontalDynamics, q0: np.ndarray) -> np.ndarray:
    """dq per unit stance-ankle roll with the free foot's y and z kept (the hips follow the
    ankle, as the closed chain of double stance makes them) [-]: dq_0 = 1,
    J_yz[:, 1:3] dq_1:3 = -J_yz[:, 0]. On a passive ankle such a lean moves the COG off the
    ankle: it is no equilibrium (the inhibitor's ``lean_limit_rad``)."""
    jac = dyn.foot_jacobian(q0)[1:3, :3]
    gain = np.zeros(dyn.model.nv)
    gain[0] = 1.0
    gain[1:3] = -np.linalg.solve(jac[:, 1:3], jac[:, 0])
    return gain


def foot_gain(dyn: FrontalDynamics, q0: np.ndarray) -> np.ndarray:
    """dq = G dyz over the three roll joints: the free foot's y, z move by dyz and the passive
    stance ankle's static torque does not change (the COG stays over the ankle)."""
    jac = dyn.foot_jacobian(q0)[1:3, :3]
    stiff = np.array(pin.computeGeneralizedGravityDerivatives(dyn.model, dyn.data, q0))
    rows = np.vstack([jac, stiff[0, :3]])
    gain = np.zeros((dyn.model.nv, 2))
    gain[:3] = np.linalg.solve(rows, np.vstack([np.eye(2), np.zeros((1, 2))]))
    return gain


#: The schedules of this process, by what they depend on (``_schedule_key``): a simulation of a
#: plan already simulated reuses its 70-140 LQR designs (18 % of a frontal run's time).
_SCHEDULES: dict[bytes, list[tuple[float, SingleStanceDesign]]] = {}
#: At most this many schedules are kept (the oldest go first).
SCHEDULE_CACHE_SIZE = 32


def _schedule_key(dyn: FrontalDynamics, times_s: np.ndarray, postures: np.ndarray,
                  actuated: np.ndarray | None) -> bytes:
    """A digest of everything a schedule is computed from: the model's inertias, joint and
    free-foot placements, gravity, damping, torque limits and motor lag, the contact binding,
    the design times and postures and the actuated joints."""
    m = dyn.model
    numbers = [np.r_[m.inertias[i].mass, m.inertias[i].lever, m.inertias[i].inertia.ravel(),
                     m.jointPlacements[i].translation, m.jointPlacements[i].rotation.ravel()]
               for i in range(m.njoints)]
    foot = m.frames[dyn.foot_frame].placement
    numbers += [foot.translation, foot.rotation.ravel(), m.gravity.linear, dyn.damping,
                dyn.tau_max, [dyn.motor_time_constant_s], times_s, postures.ravel(),
                [-1.0] if actuated is None else np.asarray(actuated, dtype=float)]
    digest = hashlib.sha256(np.concatenate([np.ravel(n) for n in numbers]).tobytes())
    digest.update(f"{dyn.binding}/{dyn.stance}/{m.nq}".encode())
    return digest.digest()


def schedule_single_stance(
    dyn: FrontalDynamics,
    reference: FrontalReference,
    actuated: np.ndarray | None = None,
    spacing_s: float = SCHEDULE_SPACING_S,
) -> list[tuple[float, SingleStanceDesign]]:
    """Designs along the plan's single-stance postures, one per ``spacing_s`` (the schedule
    within single stance; the controller uses the nearest in time). Computed once per
    process for the same model, postures and actuated joints (``_SCHEDULES``)."""
    plan = reference.plan
    angles = reference.samples("q")
    single = np.flatnonzero(~reference.double)
    if single.size == 0:
        times, picks = np.zeros(1), np.zeros(1, dtype=int)
    else:
        picks = single[::max(int(round(spacing_s * reference.rate_hz)), 1)]
        times = np.asarray(plan.time_s)[picks]
    key = _schedule_key(dyn, times, angles[picks], actuated)
    if key not in _SCHEDULES:
        if len(_SCHEDULES) >= SCHEDULE_CACHE_SIZE:
            del _SCHEDULES[next(iter(_SCHEDULES))]
        _SCHEDULES[key] = [(float(t), design_single_stance(dyn, angles[k], actuated))
                           for t, k in zip(times, picks, strict=True)]
    return list(_SCHEDULES[key])
