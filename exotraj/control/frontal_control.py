"""Frontal-plane run-time control: gain scheduling between double and single stance ([0067]).

**Double stance** ([0068]-[0069]): the chain is closed through the bound free foot; the five
motors (stance ankle roll, both hip rolls, free hip pitch and knee) over-actuate its two DOF,
so the contact force on the free foot is a free input: inverse dynamics on the constraint
manifold, a_c = a_ref + Kp e + Kd e' projected (M-consistently) onto J a = -J' v, then
tau = M a_c + h + D v - J^T f_des. With a rigid contact the force realised is exactly f_des:
sideways (x, y) force zero on the unloading foot, vertical force the plan's, pulled below zero
(``UNLOAD_PULL_N``) over ``UNLOAD_RAMP_S`` before a planned single stance so that the foot
unloads and the contact opens where the measured reaction reaches zero.

**Single stance** ([0070]-[0074], [0080]): the stance ankle roll is PASSIVE (zero motor torque,
the patent's under-actuated reading); only the two hip rolls (and, step machine, the free hip
pitch and knee) act. The designed controller is an LQR on the linearization at the
single-stance posture of the plan (in place of the patent's mu-synthesis): u = tau_ff - K x,
x = (q - q_ref, v - v_ref). Its velocity columns are the hips' local velocity loop of [0080].
For the ``vertical`` binding the design is on the 3-DOF constrained model (null-space
coordinates of the guide). ``single_stance_controllability`` is the rank test of [0074].

**Free-foot admittance** ([0075], [0078]): the patient's intended foot force F_o (from EMG)
drives the desired offset yz_o of the free foot through diag(1/(k_f + b_f s)), with
k_f = k_hip / L^2 and b_f = beta_hip / L^2 (the protocol's hip-roll compliance seen at the foot
at leg length L). The offset enters the joint reference through dq = G dyz, G solving the foot
y/z Jacobian together with "no change of the passive ankle's static torque" (balance).

**Free-foot clearance**: in single stance, until the foot is set down, its height reference
(plan + admittance offset) has a smooth floor at ``CLEARANCE_M`` above the ground
(``floor_lift_m``): the shipped protocols hold the free foot "unloaded at lift 0" for 1 s right
after the lift-off, and with the patient's EMG noise on the admittance such a foot would
scrape the floor and chatter on it. The floor is blended in over ``CLEARANCE_BLEND_S`` after
the lift-off and out over the same time before the planned touchdown; it has no effect on a
lift above 2 ``CLEARANCE_M`` (the plan's lifts are reached unchanged).

**Set-down**: whenever single stance lasts into a planned double stance (outside the unloading
ramp before a planned lift-off), the foot's height reference is ramped over ``SET_DOWN_RAMP_S``
from the planned touchdown to ``SET_DOWN_DEPTH_M`` below the floor, whatever the admittance
offset: the foot is set down however the contact got there (a foot that bounced off at its
touchdown is set down again).

**Bumpless hand-over**: at a switch, the difference between the last command and the new
controller's command decays with ``BUMPLESS_TIME_CONSTANT_S``. At a touchdown its part that
only loads the new contact (J^T lambda, no acceleration on the contact manifold) is dropped:
the hand-over stays bumpless in the motion and the foot's vertical force starts at its
commanded value instead of carrying the single-stance controller's pull (a foot landing while
its velocity feedback brakes the descent would otherwise be pulled off the floor again).

The simulator asks ``unloading`` (the double-stance force is being ramped through zero: a
lift-off is meant) and ``setting_down`` (a touchdown is meant) for its switching hysteresis.

Switching stability: ``frontal_switching.dwell_time`` (per-mode Lyapunov functions and the
lift-off / impact jump maps): 0.31 s for the default patient on ``weight_shift``; the
controller asks for a ``MIN_DWELL_S`` stay after an early touchdown before unloading again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from exotraj.errors import DesignError
from exotraj.reference.plan import Plan
from exotraj.simulation.frontal_dynamics import FrontalDynamics

__all__ = [
    "BUMPLESS_TIME_CONSTANT_S",
    "CLEARANCE_BLEND_S",
    "CLEARANCE_M",
    "DOUBLE_STANCE_BANDWIDTH_RAD_S",
    "MIN_DWELL_S",
    "UNLOAD_PULL_N",
    "UNLOAD_RAMP_S",
    "FrontalController",
    "FrontalReference",
    "SingleStanceDesign",
    "design_single_stance",
    "floor_lift_m",
    "schedule_single_stance",
    "single_stance_controllability",
]

#: Double-stance error dynamics e'' + 2 zeta w e' + w^2 e = 0: w [rad/s], zeta = 1.
DOUBLE_STANCE_BANDWIDTH_RAD_S = 10.0
#: The vertical force commanded on the unloading foot ends this far below zero [N] (about 1 %
#: of body weight: the foot lifts off cleanly, without a torque jump).
UNLOAD_PULL_N = 8.0
#: Until the unloading ramp, the free foot keeps at least this vertical force [N] (about 2 %
#: of body weight), so that the contact does not open before it is meant to.
PRELOAD_N = 20.0
#: In single stance the foot's height reference is kept at least this far above the floor
#: (a smooth floor, module docstring), blended in over ``CLEARANCE_BLEND_S`` after the lift-off
#: [m]: 4 mm, above the foot's noise-driven excursion about its reference (measured <= 1.5
#: mm with the EMG noise on) and small beside the plan's 4 cm and 10 cm lifts, so a foot
#: planned "unloaded at lift 0" does not scrape the floor.
CLEARANCE_M = 0.004
CLEARANCE_BLEND_S = 0.5
#: The pull ramps in over the last part of double stance before a planned single stance [s].
UNLOAD_RAMP_S = 0.6
#: Shortest stay in a stance the controller asks for (the dwell time of the switching
#: argument, ``frontal_switching``) [s].
MIN_DWELL_S = 0.4
#: Time constant of the bumpless hand-over of the motor command at a switch [s].
BUMPLESS_TIME_CONSTANT_S = 0.08
#: LQR weights: the error scales that cost one unit: joint angle [rad], rate [rad/s], motor
#: torque [N m] (Bryson's rule).
LQR_ANGLE_SCALE_RAD = 0.02
LQR_RATE_SCALE_RAD_S = 0.3
LQR_TORQUE_SCALE_NM = 40.0
#: ... and the free foot's y, z position error [m] (the admittance outputs of [0078]).
LQR_FOOT_SCALE_M = 0.005
#: A controllability matrix is of full rank when its smallest singular value, relative to the
#: largest, is above this (the state scales differ by ~1e2; round-off is ~1e-16).
RANK_TOLERANCE = 1e-10
#: Spacing of the single-stance LQR designs along the plan [s].
SCHEDULE_SPACING_S = 0.1
#: The foot is commanded this far below the floor to set it down at the end of single stance.
SET_DOWN_DEPTH_M = 0.002
#: ... ramped in over this time [s] (a step would jerk the hips: the foot's height is
#: reached through the pelvis tilt, about 20 deg/m).
SET_DOWN_RAMP_S = 0.2


class FrontalReference:
    """The plan sampled at any time by linear interpolation (held past its ends).

    ``overrides``: arrays (n_samples, ...) that replace the plan's, by name ("q", "v", "a",
    "tau", ...): a re-solved reference on the plan's grid (``frontal_balance``)."""

    def __init__(self, plan: Plan, overrides: dict[str, np.ndarray] | None = None) -> None:
        self.plan = plan
        self.rate_hz = float(plan.protocol.rate_hz)
        self.n = len(plan.time_s)
        self._arrays = {
            "q": np.asarray(plan.angle_rad),
            "v": np.asarray(plan.velocity_rad_s),
            "a": np.asarray(plan.acceleration_rad_s2),
            "tau": np.asarray(plan.torque_nm),
            "force": np.asarray(plan.contact_force_n),
            "foot": np.asarray(plan.foot_m),
            "com": np.asarray(plan.com_m),
            "zmp": np.asarray(plan.zmp_m),
        }
        for name, arr in (overrides or {}).items():
            if name not in self._arrays or np.shape(arr) != self._arrays[name].shape:
                raise DesignError(f"FrontalReference override {name!r}: unknown or misshapen")
            self._arrays[name] = np.asarray(arr, dtype=float)
        self.double = np.asarray(plan.double_stance, dtype=bool)
        changes = np.flatnonzero(self.double[1:] != self.double[:-1]) + 1
        self.change_times_s = plan.time_s[changes]
        self.liftoff_times_s = plan.time_s[changes[~self.double[changes]]]
        self.touchdown_times_s = plan.time_s[changes[self.double[changes]]]

    @property
    def duration_s(self) -> float:
        return float(self.plan.time_s[-1])

    def samples(self, name: str) -> np.ndarray:
        """The whole array ``name`` on the plan's grid, (n_samples, ...)."""
        return self._arrays[name]

    def sample(self, name: str, t: float) -> np.ndarray:
        x = min(max(t * self.rate_hz, 0.0), self.n - 1.0)
        k = min(int(x), self.n - 2)
        w = x - k
        arr = self._arrays[name]
        return (1.0 - w) * arr[k] + w * arr[k + 1]

    def is_double(self, t: float) -> bool:
        k = min(max(int(round(t * self.rate_hz)), 0), self.n - 1)
        return bool(self.double[k])

    def unload_force_n(self, t: float) -> float:
        """The vertical force commanded on the free foot in double stance [N]: the plan's, at
        least ``PRELOAD_N``, blended (smoothstep over ``UNLOAD_RAMP_S``) to -``UNLOAD_PULL_N``
        at the planned lift-off; it crosses zero where the contact then opens."""
        planned = max(float(self.sample("force", t)[2]), PRELOAD_N)
        ahead = self.liftoff_times_s[self.liftoff_times_s >= t - 1e-9]
        if ahead.size == 0:
            return planned
        s = 1.0 - (ahead[0] - t) / UNLOAD_RAMP_S
        if s <= 0.0:
            return planned
        s = min(s, 1.0)
        s = s * s * (3.0 - 2.0 * s)
        return (1.0 - s) * planned - s * UNLOAD_PULL_N

    def in_unload_ramp(self, t: float) -> bool:
        """Whether ``t`` lies within ``UNLOAD_RAMP_S`` before a planned lift-off (the double
        stance force is being ramped through zero)."""
        ahead = self.liftoff_times_s[self.liftoff_times_s >= t - 1e-9]
        return bool(ahead.size and ahead[0] - t < UNLOAD_RAMP_S)

    def set_down_due(self, t: float) -> bool:
        """Whether the plan is in double stance outside an unloading ramp: a foot still in the
        air must be set down."""
        return self.is_double(t) and not self.in_unload_ramp(t)

    def until_touchdown_s(self, t: float) -> float:
        """Time to the next planned touchdown after ``t`` [s] (inf if none)."""
        ahead = self.touchdown_times_s[self.touchdown_times_s > t + 1e-9]
        return float(ahead.min()) - t if ahead.size else math.inf

    def since_touchdown_s(self, t: float) -> float:
        """Time since the last planned touchdown at or before ``t`` [s] (inf if none)."""
        past = self.touchdown_times_s[self.touchdown_times_s <= t + 1e-9]
        return t - float(past.max()) if past.size else math.inf


@dataclass(frozen=True, slots=True)
class SingleStanceDesign:
    """The single-stance LQR. gain: (n_act, 2 nq) on (q - q_ref, v - v_ref) [N m/rad],
    [N m s/rad]; actuated: joint indices; posture_rad: linearization point; a, b: the
    linearized (reduced) model; closed_loop_poles [1/s]; foot_gain: dq/d(yz) [rad/m]."""

    gain: np.ndarray
    actuated: np.ndarray
    posture_rad: np.ndarray
    a: np.ndarray
    b: np.ndarray
    basis: np.ndarray
    closed_loop_poles: np.ndarray
    foot_gain: np.ndarray


def _linear_model(
    dyn: FrontalDynamics, q0: np.ndarray, actuated: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, N): x' = A x + B u in the coordinates q = q0 + N z of the binding."""
    model, data = dyn.model, dyn.data
    mass = pin.crba(model, data, q0)
    mass = np.triu(mass) + np.triu(mass, 1).T
    stiff = np.array(pin.computeGeneralizedGravityDerivatives(model, data, q0))
    n = model.nv
    if dyn.binding == "vertical":
        basis = scipy.linalg.null_space(dyn.foot_jacobian(q0)[:2])
    else:
        basis = np.eye(n)
    select = np.zeros((n, len(actuated)))
    select[actuated, np.arange(len(actuated))] = 1.0
    m_z = basis.T @ mass @ basis
    k_z = basis.T @ stiff @ basis
    d_z = basis.T @ np.diag(dyn.damping) @ basis
    minv = np.linalg.inv(m_z)
    nz = basis.shape[1]
    a = np.block([[np.zeros((nz, nz)), np.eye(nz)], [-minv @ k_z, -minv @ d_z]])
    b = np.vstack([np.zeros((nz, len(actuated))), minv @ basis.T @ select])
    return a, b, basis


def single_stance_controllability(
    dyn: FrontalDynamics, q0: np.ndarray, actuated: np.ndarray
) -> tuple[int, int, float]:
    """Rank test of [0074]: (rank, n_states, relative smallest singular value) of the
    controllability matrix [B, AB, ...] of the linearized single-stance model, inputs the
    ``actuated`` joints only (the stance ankle passive)."""
    a, b, _ = _linear_model(dyn, q0, actuated)
    n = a.shape[0]
    blocks, cur = [], b
    for _ in range(n):
        blocks.append(cur)
        cur = a @ cur
    ctrb = np.hstack(blocks)
    # Scale the rows so that angles and rates weigh alike before the SVD.
    ctrb = ctrb / np.linalg.norm(ctrb, axis=1, keepdims=True)
    sv = np.linalg.svd(ctrb, compute_uv=False)
    rel = float(sv[-1] / sv[0])
    return int(np.sum(sv / sv[0] > RANK_TOLERANCE)), n, rel


def design_single_stance(
    dyn: FrontalDynamics, q0: np.ndarray, actuated: np.ndarray | None = None
) -> SingleStanceDesign:
    """The LQR of the single-stance model linearized at ``q0`` (passive stance ankle)."""
    act = np.arange(1, dyn.model.nv) if actuated is None else np.asarray(actuated)
    a, b, basis = _linear_model(dyn, q0, act)
    nz = basis.shape[1]
    q_w = np.diag([1.0 / LQR_ANGLE_SCALE_RAD**2] * nz + [1.0 / LQR_RATE_SCALE_RAD_S**2] * nz)
    c_foot = dyn.foot_jacobian(q0)[1:3] @ basis
    q_w[:nz, :nz] += c_foot.T @ c_foot / LQR_FOOT_SCALE_M**2
    r_w = np.eye(len(act)) / LQR_TORQUE_SCALE_NM**2
    try:
        p = scipy.linalg.solve_continuous_are(a, b, q_w, r_w)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise DesignError(f"single-stance LQR at {np.round(q0, 3)} rad: {err}") from err
    k_z = np.linalg.solve(r_w, b.T @ p)
    pinv = np.linalg.pinv(basis)
    gain = np.hstack([k_z[:, :nz] @ pinv, k_z[:, nz:] @ pinv])
    poles = np.linalg.eigvals(a - b @ k_z)
    if not np.all(poles.real < 0):
        raise DesignError(f"single-stance LQR is not stabilising: poles {poles}")
    return SingleStanceDesign(gain, act, np.array(q0), a, b, basis, poles, _foot_gain(dyn, q0))


def schedule_single_stance(
    dyn: FrontalDynamics,
    reference: FrontalReference,
    actuated: np.ndarray | None = None,
    spacing_s: float = SCHEDULE_SPACING_S,
) -> list[tuple[float, SingleStanceDesign]]:
    """LQR designs along the plan's single-stance postures, one per ``spacing_s`` (the
    schedule within single stance; the controller uses the nearest in time)."""
    plan = reference.plan
    angles = reference.samples("q")
    single = np.flatnonzero(~reference.double)
    if single.size == 0:
        return [(0.0, design_single_stance(dyn, angles[0], actuated))]
    step = max(int(round(spacing_s * reference.rate_hz)), 1)
    picks = single[::step]
    return [(float(plan.time_s[k]), design_single_stance(dyn, angles[k], actuated)) for k in picks]


def _foot_gain(dyn: FrontalDynamics, q0: np.ndarray) -> np.ndarray:
    """dq = G dyz over the three roll joints: the free foot's y, z move by dyz and the passive
    stance ankle's static torque does not change (the COG stays over the ankle)."""
    jac = dyn.foot_jacobian(q0)[1:3, :3]
    stiff = np.array(pin.computeGeneralizedGravityDerivatives(dyn.model, dyn.data, q0))
    rows = np.vstack([jac, stiff[0, :3]])
    gain = np.zeros((dyn.model.nv, 2))
    gain[:3] = np.linalg.solve(rows, np.vstack([np.eye(2), np.zeros((1, 2))]))
    return gain


def _smoothstep(x: float) -> float:
    s = min(max(x, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def floor_lift_m(height_m: float, clearance_m: float) -> float:
    """What to add to a foot height reference ``height_m`` [m] to give it a smooth floor at
    ``clearance_m`` [m]: h = c for z <= 0, c + z^2 / (4 c) up to 2 c, then z (continuous in
    value and slope, never below c, unchanged above 2 c). Returns h(z) - z [m]."""
    c = clearance_m
    if c <= 0.0 or height_m >= 2.0 * c:
        return 0.0
    if height_m <= 0.0:
        return c - height_m
    return c + height_m * height_m / (4.0 * c) - height_m


@dataclass(frozen=True, slots=True)
class FootAdmittance:
    """diag(1/(k_f + b_f s)) from the intended foot force [N] to the foot offset [m]."""

    stiffness_n_m: float
    viscosity_ns_m: float


class FrontalController:
    """Gain-scheduled frontal controller (module docstring); ``command`` once per period."""

    def __init__(
        self,
        dyn: FrontalDynamics,
        reference: FrontalReference,
        designs: list[tuple[float, SingleStanceDesign]],
        admittance: FootAdmittance,
        ankle_feedforward: bool = True,
        ankle_compliance: tuple[float, float] = (300.0, 30.0),
    ) -> None:
        self.dyn = dyn
        self.ref = reference
        self.designs = designs
        self._design_times = np.array([d[0] for d in designs])
        self.design = designs[0][1]
        self.admittance = admittance
        self.foot_offset_m = np.zeros(2)
        self._double: bool | None = None
        self._last_u = np.zeros(dyn.model.nv)
        self._bump = np.zeros(dyn.model.nv)
        self._switch_t = -math.inf
        w = DOUBLE_STANCE_BANDWIDTH_RAD_S
        self.kp, self.kd = w * w, 2.0 * w
        self.ankle_override: tuple[float, float] | None = None  # inhibitor: (k, beta)
        self.ankle_feedforward = ankle_feedforward
        self.ankle_compliance = ankle_compliance
        self.ankle_offset_rad = 0.0

    def update_admittance(
        self,
        force_n: np.ndarray,
        dt: float,
        frozen: bool,
        stiffness_factor: float = 1.0,
        ankle_torque_nm: float = 0.0,
    ) -> None:
        """Integrate b_f yz' = F - k_f yz; ``frozen``: the patient's input ignored and the
        offset pulled back with the stiffness multiplied by ``stiffness_factor`` ([0117])."""
        k = self.admittance.stiffness_n_m * (stiffness_factor if frozen else 1.0)
        f = np.zeros(2) if frozen else np.asarray(force_n, dtype=float)
        self.foot_offset_m = (
            self.foot_offset_m + dt * (f - k * self.foot_offset_m) / self.admittance.viscosity_ns_m
        )
        # The stance ankle's compliance ([0044]): beta theta_o' + k theta_o = C_o.
        k_a = self.ankle_compliance[0] * (stiffness_factor if frozen else 1.0)
        c_o = 0.0 if frozen else ankle_torque_nm
        self.ankle_offset_rad += dt * (c_o - k_a * self.ankle_offset_rad) / self.ankle_compliance[1]

    def references(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        q_ref = self.ref.sample("q", t) + self.design.foot_gain @ self.foot_offset_m
        q_ref[0] += self.ankle_offset_rad
        return q_ref, self.ref.sample("v", t)

    def unloading(self, t: float) -> bool:
        """Whether, in double stance at ``t``, the free foot's force is being ramped through
        zero (a lift-off is meant): before a planned lift-off or while the plan is in single
        stance, and at least ``MIN_DWELL_S`` after the last touchdown."""
        wanted = self.ref.in_unload_ramp(t) or not self.ref.is_double(t)
        return wanted and t - self._switch_t >= MIN_DWELL_S

    def setting_down(self, t: float) -> bool:
        """Whether, in single stance at ``t``, the foot is being set down (a touchdown is
        meant)."""
        return self.ref.set_down_due(t)

    def foot_lift_m(self, t: float) -> float:
        """The single-stance correction of the foot's height reference at ``t`` [m]: the
        clearance floor, or the set-down depth (module docstring); 0 in double stance."""
        if self._double is not False:
            return 0.0
        z = float(self.ref.sample("foot", t)[2]) + float(self.foot_offset_m[1])
        if self.setting_down(t):  # the clearance has faded out at the planned touchdown
            ramp = min(self.ref.since_touchdown_s(t) / SET_DOWN_RAMP_S, 1.0)
            return ramp * (-z - SET_DOWN_DEPTH_M)
        fade = _smoothstep((t - self._switch_t) / CLEARANCE_BLEND_S)
        fade *= _smoothstep(self.ref.until_touchdown_s(t) / CLEARANCE_BLEND_S)
        return floor_lift_m(z, CLEARANCE_M * fade)

    def command(self, t: float, q: np.ndarray, v: np.ndarray, double: bool) -> np.ndarray:
        """The motor torque command [N m] for the measured state and contact mode."""
        switched = self._double is not None and double != self._double
        if switched:
            self._switch_t = t
        self._double = double
        u = self._double_stance(t, q, v) if double else self._single_stance(t, q, v)
        if switched:
            self._bump = self._last_u - u
            if double:
                self._bump = self._motion_part(q, self._bump)
        u = u + self._bump * math.exp(-(t - self._switch_t) / BUMPLESS_TIME_CONSTANT_S)
        self._last_u = u
        return u

    def _motion_part(self, q: np.ndarray, torque: np.ndarray) -> np.ndarray:
        """``torque`` without its part J^T lambda that only loads the contact [N m]:
        b - J^T (J M^-1 J^T)^-1 J M^-1 b, so that J M^-1 b = 0 (no change of the force)."""
        mass = pin.crba(self.dyn.model, self.dyn.data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        jac = self.dyn.foot_jacobian(q)
        minv_b = np.linalg.solve(mass, torque)
        minv_jt = np.linalg.solve(mass, jac.T)
        return torque - jac.T @ np.linalg.solve(jac @ minv_jt, jac @ minv_b)

    def _double_stance(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        model, data, dyn = self.dyn.model, self.dyn.data, self.dyn
        q_ref, v_ref = self.references(t)
        a_des = self.ref.sample("a", t) + self.kp * (q_ref - q) + self.kd * (v_ref - v)
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        h = pin.nonLinearEffects(model, data, q, v)
        jac = dyn.foot_jacobian(q)
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        gamma = pin.getFrameClassicalAcceleration(
            model, data, dyn.foot_frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        ).linear
        minv_jt = np.linalg.solve(mass, jac.T)
        a_c = a_des - minv_jt @ np.linalg.solve(jac @ minv_jt, jac @ a_des + gamma)
        # After a touchdown the foot keeps PRELOAD_N for MIN_DWELL_S, then is unloaded again
        # if the plan wants it (an early touchdown, or one within the unloading ramp).
        s = _smoothstep((t - self._switch_t - MIN_DWELL_S) / UNLOAD_RAMP_S)
        after_dwell = (1.0 - s) * PRELOAD_N - s * UNLOAD_PULL_N
        fz = self.ref.unload_force_n(t)
        if not self.ref.is_double(t):
            fz = after_dwell
        elif self.ref.in_unload_ramp(t):
            fz = max(fz, after_dwell)
        force = np.array([0.0, 0.0, fz])
        return mass @ a_c + h + dyn.damping * v - jac.T @ force

    def _single_stance(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        self.design = self.designs[int(np.argmin(np.abs(self._design_times - t)))][1]
        q_ref, v_ref = self.references(t)
        q_ref = q_ref + self.design.foot_gain[:, 1] * self.foot_lift_m(t)
        x = np.concatenate([q - q_ref, v - v_ref])
        u = np.zeros(self.dyn.model.nv)
        act = self.design.actuated
        u[act] = self.ref.sample("tau", t)[act] - self.design.gain @ x
        if self.ankle_feedforward and 0 not in act:
            u[0] = self.ref.sample("tau", t)[0]
        if self.ankle_override is not None:
            k, beta = self.ankle_override
            u[0] = k * (q_ref[0] - q[0]) - beta * v[0]
        return u
