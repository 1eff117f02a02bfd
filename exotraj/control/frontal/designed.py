"""The frontal H-infinity design (Fig. 12, ``exotraj design --plane frontal``) in the closed loop.

``exotraj.design.folder.read_frontal_design`` reads and validates the folder (controller.npz +
controller.json); ``simulation.frontal.designed.DesignedFrontal.attach`` puts it into a frontal run
made with the passive
stance ankle: ``DesignedFrontalController`` is the scheduled ``FrontalController`` with its
single-stance law replaced by the design. How the design's signals are read in the nonlinear loop:

- **Reference.** The design is linearized at the balanced single-stance posture; its
  deviations are read about the plan's passive-ankle single-stance trajectory (the plan's q, v,
  and its torque as feedforward: the plan needs no stance-ankle torque there, so the design's
  zero-torque ankle is consistent with it). theta_error = q - q_ref on the three roll joints
  (q_ref with the set-down ramp of ``FrontalController.foot_lift_m``, and WITHOUT the
  foot-admittance offset: the design makes the admittance itself from the EMG);
  theta_dot_meas = v - v_ref (the design's reference has no velocity, the plan's motion is the
  feedforward's, as in ``designed``).
- **Outputs.** u are the hips' velocity commands about the reference: the local velocity loop
  of [0080] gives tau_hip = tau_ff + K_v (v_ref + u - v) with the design's K_v; the motor lag
  is the simulator's. The stance ankle's command is zero (passive).
- **Held joints.** The design holds the free hip pitch and knee pitch (its model locks them).
  They keep the existing law's cascade on their own error only: tau = tau_ff + k_v (v_ref -
  K_o[j, j] (q_j - q_ref,j) - K_o[j, n + j] (v_j - v_ref,j) - v_j), k_v and K_o the diagonal
  entries of the scheduled LQR cascade (``frontal_design``) at the current plan time.
- **Patient.** The design's patient is two intended hip torques C_o: measured by the EMG
  (y_o = C_o) and acting on the hips through the muscle lag tau_musc c_p' = C_o - c_p.
  The scenarios give the patient's intended free-foot force F (y, z) [N] instead; it is read as
  the hip torques whose desired displacement J_bal diag(1/k_o) C_o equals the existing
  admittance's F / k_f (k_f = k_hip / L^2, ``frontal_scenarios``): C_o = k_o J_bal^-1 F / k_f.
  ``hip_intention_nm`` adds hip torques directly; with a seed, the hips' EMG tone
  (``frontal_scenarios.EMG_NOISE_NM`` per hip, low-passed) is added to the intention (the
  foot-force noise of the scenario is not used). c_p acts on the body
  (``FrontalInputs.patient_joint_nm``); the intention is engaged in single stance only (in
  double stance the patient's actions go into the ground, as the base reads them). The EMG is
  ignored by the design while the inhibitor freezes the compliance.
- **Hand-over.** In double stance the design's state runs on the measured errors (a tracking
  hand-over: its state is the loop's at the lift-off); the torque difference to the last
  double-stance command decays through ``FrontalController.command`` (the ankle's part
  dropped: it is passive); at the set-down the existing double-stance law takes over the same
  way (its contact-loading part dropped), its reference starting at the measured posture and
  velocity and joining the plan over ``SET_DOWN_BLEND_S`` (a cubic Hermite of the offset):
  a foot set down while the swing of a push is not over (weight_shift foot_move_push: the
  hips 4 deg off, 0.7 rad/s) would otherwise be snapped to the plan by the 10 rad/s
  double-stance law, which on a 20 N loaded free foot tips the ZMP off the stance foot 50 ms
  after the touchdown (measured). While the inhibitor engages the ankle motor
  the existing inhibited LQR runs and the design's state is reset when it releases.
- **Schedule.** A folder of ``exotraj design --plane frontal --schedule-exercise NAME``
  holds the design at the lift-off posture and one at the lifted hold (``hold/``,
  ``exotraj.design.folder``; a folder without one runs its single design). They run
  IN PARALLEL on the same inputs (each keeps its own state), their hip torques
  K_v,i (v_ref + u_i - v) blended by weights of the MEASURED free hip roll on the designs'
  nodes (``frontal_designed_loop.plateau_weights``: each design alone within 3 deg of its
  node, linear between), as ``scheduled`` blends the sagittal ones by a measured angle:
  weighed by the plan's angle instead, the bell of lift_push (a 0.4 rad swing of the hips)
  drives the hold design alone into postures where it is unstable (the hold design alone at
  the lift-off posture: +3.9 +- 11.4j rad/s; measured: lost at 6.84 s), weighed by the
  measured one the equilibrium is kept. The frozen loop (``linear_closed_loop``) at the hold
  has its slowest poles at -1.70 and -1.76 +- 2.75j rad/s (one design: -0.34 +- 2.30j).
- **Range guard.** The hips' blended velocity command is clipped to at most
  ``RANGE_RATE_1_S`` x the distance to ``RANGE_MARGIN_RAD`` inside their range: the bell of
  weight_shift lift_push swings the stance hip 23 deg from the hold's 8.4 deg, 1.5 deg past
  its 30 deg end (measured without the guard). The guard acts only near the range ends.
- **Clearance by the free leg's pitch.** The base's 4 mm floor under the foot's height
  reference is a reference the design was not made for (its ``reference_range_m`` is 0: no
  feedforward) and it answers it through the right-half-plane zero: blended in over 0.5 s it
  dips the foot 5.7 mm. So the hip rolls track the plan's own lift, and the floor is made by
  the held joints, which lift the foot without that zero (``frontal_designed_clearance``: a
  fold hip +phi, knee -2 phi, whose rise is the smooth 1 cm floor under the larger of the
  planned height and the height the MEASURED rolls give; the fold is the held joints'
  reference, its gravity torque their feedforward). The measured floor also keeps the
  swing of a push from putting the foot down before the plan does.
- **Record.** ``foot_offset_m`` is the design's desired displacement yz_0 = J_bal theta_o
  (the run's foot reference shows it); it does not enter q_ref.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from exotraj.control.frontal.clearance import FOLD_JOINTS, LegClearance
from exotraj.control.frontal.controller import FrontalController
from exotraj.control.frontal.designed_loop import (
    HIPS,
    ROLL_JOINTS,
    blend_weights,
    linear_closed_loop,
)
from exotraj.control.sagittal.designed import desired_admittance_filter
from exotraj.design.folder import SCHEDULE_JOINT, FrontalDesign

__all__ = [
    "DesignedFrontalController",
    "FrontalDesign",
    "HipPatient",
    "linear_closed_loop",
]

#: After a touchdown the double-stance law's reference starts at the measured posture and
#: joins the plan over this [s] (module docstring).
SET_DOWN_BLEND_S = 1.0
#: The hips' range guard: no velocity command towards a range end closer than the margin
#: [rad], at most the rate [1/s] x the distance to it (module docstring).
RANGE_MARGIN_RAD = math.radians(2.0)
RANGE_RATE_1_S = 5.0


class HipPatient:
    """The design's patient (block 30): intended hip torques C_o(t) [N m] (2,), engaged in
    single stance only (in double stance the patient's actions go into the ground, as the
    passive-ankle ``FrontalController`` reads them), through the exact zero-order hold of the
    muscle lag tau_musc c_p' = C_o - c_p; ``emg_nm`` the last C_o, ``torque_nm`` c_p on the
    model's joints (nq,). ``update`` runs once per control period."""

    def __init__(
        self,
        intention_nm: Callable[[float], np.ndarray],
        muscle_time_constant_s: float,
        dt_s: float,
        n_joints: int,
    ) -> None:
        self.intention_nm = intention_nm
        self._a = math.exp(-dt_s / muscle_time_constant_s)
        self.emg_nm = np.zeros(2)
        self.muscle_nm = np.zeros(2)
        self._n = n_joints

    def update(self, t: float, engaged: bool) -> None:
        self.muscle_nm = self._a * self.muscle_nm + (1.0 - self._a) * self.emg_nm
        self.emg_nm = np.asarray(self.intention_nm(t), float) if engaged else np.zeros(2)

    def torque_nm(self, t: float) -> np.ndarray:
        tau = np.zeros(self._n)
        tau[list(HIPS)] = self.muscle_nm
        return tau


class DesignedFrontalController(FrontalController):
    """``FrontalController`` (passive ankle) with the frontal design in single stance (module
    docstring); built from a configured one, whose double stance, set-down, hand-over and
    inhibited fallback it keeps."""

    def __init__(
        self,
        base: FrontalController,
        design: FrontalDesign,
        patient: HipPatient,
    ) -> None:
        for name, value in vars(base).items():
            setattr(self, name, value)
        self.frontal_design = design
        self.patient = patient
        self.schedule, _ = blend_weights(design, 0.0)
        self._xks = [np.zeros(d.A_d.shape[0]) for d in self.schedule]
        self.weights = [1.0 / len(self.schedule)] * len(self.schedule)
        self.clearance = LegClearance(base.dyn, base.ref.sample("q", 0.0))
        self.fold_rad = 0.0
        #: (q - q_ref [rad], v - v_ref [rad/s]) at the last touchdown
        self._landing: tuple[np.ndarray, np.ndarray] | None = None
        self._lower_rad = np.asarray(base.dyn.robot.lower_rad, dtype=float)
        self._upper_rad = np.asarray(base.dyn.robot.upper_rad, dtype=float)
        self._theta_o = np.zeros(2)
        self._ao, self._bo = desired_admittance_filter(
            design.stiffness_nm_rad, design.viscosity_nms_rad, design.sample_time_s
        )
        self._frozen = False
        self._updates = 0  # update_admittance runs once per sample, from t = 0

    def update_admittance(self, force_n, dt, frozen, stiffness_factor=1.0, ankle_torque_nm=0.0):
        """The ankle compliance as the base's; the foot admittance is the design's: the
        desired yz_0 = J_bal theta_o of the EMG is recorded in ``foot_offset_m``."""
        super().update_admittance(np.zeros(2), dt, frozen, stiffness_factor, ankle_torque_nm)
        self._frozen = frozen
        t = self._updates * dt
        self._updates += 1
        self.patient.update(t, engaged=self._double is False)
        c_o = np.zeros(2) if frozen else self.patient.emg_nm
        self._theta_o = self._ao * self._theta_o + self._bo * c_o
        self.foot_offset_m = self.frontal_design.foot_map @ self._theta_o

    def references(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The plan (+ the ankle compliance's lean); after a touchdown, in double stance, plus
        the measured posture's offset to the plan at the touchdown, fading out over
        ``SET_DOWN_BLEND_S`` (module docstring)."""
        q_ref = self.ref.sample("q", t) + self.design.ankle_gain * self.ankle_lean_rad
        v_ref = self.ref.sample("v", t)
        if self._double and self._landing is not None:
            s = (t - self._switch_t) / SET_DOWN_BLEND_S
            if s < 1.0:  # cubic Hermite from (e_0, e_0') to (0, 0) over SET_DOWN_BLEND_S
                e0, rate0 = self._landing
                span = SET_DOWN_BLEND_S
                q_ref = (
                    q_ref + (2 * s**3 - 3 * s**2 + 1) * e0 + (s**3 - 2 * s**2 + s) * span * rate0
                )
                v_ref = v_ref + (6 * s**2 - 6 * s) / span * e0 + (3 * s**2 - 4 * s + 1) * rate0
        return q_ref, v_ref

    def command(self, t: float, q: np.ndarray, v: np.ndarray, double: bool) -> np.ndarray:
        if double and self._double is False:  # a touchdown: the posture's offset to the plan
            self._landing = None
            q_ref, v_ref = self.references(t)
            self._landing = (q - q_ref, v - v_ref)
        if double:  # the designs' states track the measured errors (module docstring)
            q_ref, v_ref = self.references(t)
            roll = list(ROLL_JOINTS)
            y = np.concatenate([np.zeros(2), q[roll] - q_ref[roll], v[roll] - v_ref[roll]])
            for i, d in enumerate(self.schedule):
                self._xks[i] = d.A_d @ self._xks[i] + d.B_d @ y
            self.fold_rad = 0.0
        return super().command(t, q, v, double)

    def _within_range(self, q: np.ndarray, command: np.ndarray, joints: list[int]) -> np.ndarray:
        """The hips' velocity command [rad/s], kept from driving a hip within
        ``RANGE_MARGIN_RAD`` of its range: at most ``RANGE_RATE_1_S`` x the distance to that
        margin towards it (module docstring)."""
        lo = np.asarray(self._lower_rad)[joints] + RANGE_MARGIN_RAD
        hi = np.asarray(self._upper_rad)[joints] - RANGE_MARGIN_RAD
        return np.clip(command, RANGE_RATE_1_S * (lo - q), RANGE_RATE_1_S * (hi - q))

    def _fold(self, t: float, q: np.ndarray, q_plan: np.ndarray) -> float:
        """The free leg's clearance fold at ``t`` [rad] (``frontal_designed_clearance``): the
        floor under the planned height, and under the measured one."""
        if self.setting_down(t):
            return 0.0
        z = float(self.ref.sample("foot", t)[2]) + float(self.foot_offset_m[1])
        since, until = t - self._switch_t, self.ref.until_touchdown_s(t)
        z_meas = self.clearance.unfolded_height_m(q, q_plan)
        return max(
            self.clearance.fold_rad(z, since, until),
            self.clearance.fold_rad(z_meas, since, until),
        )

    def foot_lift_m(self, t: float) -> float:
        """The base's set-down ramp; no clearance floor on the rolls (the free leg's fold makes
        it: module docstring)."""
        if self._double is False and not self.setting_down(t):
            return 0.0
        return super().foot_lift_m(t)

    def _single_stance(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.ankle_override is not None and self.inhibited_designs is not None:
            self._xks = [np.zeros_like(x) for x in self._xks]  # the inhibited LQR drives
            self.fold_rad = 0.0
            return super()._single_stance(t, q, v)
        self.design = self.designs[int(np.argmin(np.abs(self._design_times - t)))][1]
        q_ref, v_ref = self.references(t)
        _, self.weights = blend_weights(self.frontal_design, q[SCHEDULE_JOINT])
        q_ref = q_ref + self.design.foot_gain[:, 1] * self.foot_lift_m(t)
        roll, hips = list(ROLL_JOINTS), list(HIPS)
        emg = np.zeros(2) if self._frozen else self.patient.emg_nm
        y = np.concatenate([emg, q[roll] - q_ref[roll], v[roll] - v_ref[roll]])
        tau_ff = self.ref.sample("tau", t)
        u = np.zeros(self.dyn.model.nv)
        gain, command = np.zeros(2), np.zeros(2)  # sum w_i K_v,i and sum w_i K_v,i v_cmd,i
        for i, (w, d) in enumerate(zip(self.weights, self.schedule, strict=True)):
            u_vel = d.C_d @ self._xks[i] + d.D_d @ y
            self._xks[i] = d.A_d @ self._xks[i] + d.B_d @ y
            gain += w * d.velocity_gain_nms_rad
            command += w * d.velocity_gain_nms_rad * (v_ref[hips] + u_vel)
        command = self._within_range(q[hips], command / gain, hips)
        u[hips] = tau_ff[hips] + gain * (command - v[hips])
        # The held joints: their own loops, about the plan folded by the clearance.
        q_plan = self.ref.sample("q", t)
        fold = self._fold(t, q, q_plan)
        dt = self.frontal_design.sample_time_s
        fold_rate = (fold - self.fold_rad) / dt
        self.fold_rad = fold
        if fold > 0.0:
            q_fold = q_plan + self.clearance.offset(fold)
            gravity = self.clearance.gravity_nm(q_fold) - self.clearance.gravity_nm(q_plan)
        else:
            gravity = np.zeros_like(tau_ff)
        q_ref = q_ref + self.clearance.offset(fold)
        v_ref = v_ref + self.clearance.offset(fold_rate)
        n = self.dyn.model.nv
        act = list(self.design.actuated)
        for j in range(n):
            if j in ROLL_JOINTS or j not in act:
                continue
            row = act.index(j)
            k_o = self.design.outer_gain[row]
            command = v_ref[j] - k_o[j] * (q[j] - q_ref[j]) - k_o[n + j] * (v[j] - v_ref[j])
            ff = tau_ff[j] + (gravity[j] if j in FOLD_JOINTS else 0.0)
            u[j] = ff + self.design.velocity_gain[row] * (command - v[j])
        return u
