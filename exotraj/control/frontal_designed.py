"""The frontal H-infinity design (Fig. 12, ``exotraj design --plane frontal``) in the closed loop.

``frontal_design_files.read_frontal_design`` reads and validates the folder (controller.npz +
controller.json); ``DesignedFrontal.attach`` puts it into a frontal run made with the passive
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
  way (its contact-loading part dropped). While the inhibitor engages the ankle motor
  the existing inhibited LQR runs and the design's state is reset when it releases.
- **No clearance floor.** The base's 4 mm floor under the foot's height reference is a
  reference the design was not made for (its ``reference_range_m`` is 0: no feedforward) and
  it answers it through the right-half-plane zero: blended in over 0.5 s it dips the foot 5.7
  mm (linear model at the design posture; in the run a touchdown 0.16 s after the lift-off).
  Without it the foot tracks the plan's own (feasible) lift.
- **Record.** ``foot_offset_m`` is the design's desired displacement yz_0 = J_bal theta_o
  (the run's foot reference shows it); it does not enter q_ref.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from exotraj.control.designed import ControllerFileError, desired_admittance_filter
from exotraj.control.frontal_control import FrontalController
from exotraj.control.frontal_design_files import (
    FrontalDesign,
    design_plane,
    linear_dc_foot_admittance,
    read_frontal_design,
)

__all__ = [
    "DesignedFrontal",
    "DesignedFrontalController",
    "FrontalDesign",
    "HipPatient",
    "design_plane",
    "linear_closed_loop",
    "linear_dc_foot_admittance",
    "read_frontal_design",
]

#: Indices of the design's joints in the frontal model (stance ankle roll, stance hip roll,
#: free hip roll); the hips among them.
ROLL_JOINTS = (0, 1, 2)
HIPS = (1, 2)
#: The random stream of the hips' EMG noise, beside the scenario's (same seed).
HIP_NOISE_STREAM = 1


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


@dataclass(frozen=True, slots=True)
class DesignedFrontal:
    """The frontal design for a run: ``design``, and ``hip_intention_nm(t)`` [N m] (2,), hip
    torques the patient intends besides the scenario's foot force (e.g. a slow step to measure
    the admittance)."""

    design: FrontalDesign
    hip_intention_nm: Callable[[float], np.ndarray] | None = None

    def attach(
        self,
        controller: FrontalController,
        inputs,
        clean,
        dyn,
        duration_s: float,
        seed: int | None = None,
    ):
        """(controller, inputs) of a passive-ankle run with the design in single stance.
        ``inputs``: the scenario's (with EMG noise), ``clean``: without; the patient's hip
        intention is the clean foot force read as hip torques plus ``hip_intention_nm`` plus,
        with ``seed``, the EMG noise ``EMG_NOISE_NM`` per hip (module docstring)."""
        from exotraj.simulation.frontal_scenarios import EMG_NOISE_NM, _noise
        from exotraj.simulation.frontal_simulator import FrontalInputs

        names = dyn.robot.joint_names
        held = tuple(n for i, n in enumerate(names) if i not in ROLL_JOINTS)
        if tuple(names[i] for i in ROLL_JOINTS) != self.design.joint_names:
            raise ControllerFileError(
                self.design.source,
                "plant.joint_names",
                list(self.design.joint_names),
                f"the simulated model's roll joints {[names[i] for i in ROLL_JOINTS]}",
            )
        if held != self.design.plant.held_joint_names:
            raise ControllerFileError(
                self.design.source,
                "plant.held_joint_names",
                list(self.design.plant.held_joint_names),
                f"{list(held)}",
            )
        if not controller.passive_ankle:
            raise ControllerFileError(
                self.design.source,
                "ankle",
                "actuated",
                "a passive stance ankle (the design's ankle carries no motor)",
            )
        to_hips = (
            np.diag(self.design.stiffness_nm_rad)
            @ np.linalg.inv(self.design.foot_map)
            / controller.admittance.stiffness_n_m
        )
        noise = None
        if seed is not None:
            noise = _noise(
                np.random.default_rng((seed, HIP_NOISE_STREAM)), duration_s, EMG_NOISE_NM, 2
            )
        extra = self.hip_intention_nm

        def intention(t: float) -> np.ndarray:
            c_o = to_hips @ np.asarray(clean.patient_foot_force_n(t), float)
            if extra is not None:
                c_o = c_o + np.asarray(extra(t), float)
            return c_o if noise is None else c_o + noise(t)

        patient = HipPatient(
            intention,
            self.design.muscle_time_constant_s,
            self.design.sample_time_s,
            dyn.model.nv,
        )
        new = DesignedFrontalController(controller, self.design, patient)
        return new, FrontalInputs(
            ankle_disturbance_nm=inputs.ankle_disturbance_nm,
            patient_ankle_nm=inputs.patient_ankle_nm,
            patient_foot_force_n=inputs.patient_foot_force_n,
            patient_joint_nm=patient.torque_nm,
        )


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
        self._xk = np.zeros(design.A_d.shape[0])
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
        q_ref = self.ref.sample("q", t) + self.design.ankle_gain * self.ankle_lean_rad
        return q_ref, self.ref.sample("v", t)

    def command(self, t: float, q: np.ndarray, v: np.ndarray, double: bool) -> np.ndarray:
        if double:  # the design's state tracks the measured errors (module docstring)
            q_ref, v_ref = self.references(t)
            roll = list(ROLL_JOINTS)
            y = np.concatenate([np.zeros(2), q[roll] - q_ref[roll], v[roll] - v_ref[roll]])
            self._xk = self.frontal_design.A_d @ self._xk + self.frontal_design.B_d @ y
        return super().command(t, q, v, double)

    def foot_lift_m(self, t: float) -> float:
        """The base's set-down ramp; no clearance floor (module docstring)."""
        if self._double is False and not self.setting_down(t):
            return 0.0
        return super().foot_lift_m(t)

    def _single_stance(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.ankle_override is not None and self.inhibited_designs is not None:
            self._xk = np.zeros_like(self._xk)  # the inhibited LQR drives; restart after it
            return super()._single_stance(t, q, v)
        self.design = self.designs[int(np.argmin(np.abs(self._design_times - t)))][1]
        q_ref, v_ref = self.references(t)
        q_ref = q_ref + self.design.foot_gain[:, 1] * self.foot_lift_m(t)
        d = self.frontal_design
        roll, hips = list(ROLL_JOINTS), list(HIPS)
        emg = np.zeros(2) if self._frozen else self.patient.emg_nm
        y = np.concatenate([emg, q[roll] - q_ref[roll], v[roll] - v_ref[roll]])
        u_vel = d.C_d @ self._xk + d.D_d @ y
        self._xk = d.A_d @ self._xk + d.B_d @ y
        tau_ff = self.ref.sample("tau", t)
        u = np.zeros(self.dyn.model.nv)
        u[hips] = tau_ff[hips] + d.velocity_gain_nms_rad * (v_ref[hips] + u_vel - v[hips])
        n = self.dyn.model.nv
        act = list(self.design.actuated)
        for j in range(n):
            if j in ROLL_JOINTS or j not in act:
                continue
            row = act.index(j)
            k_o = self.design.outer_gain[row]
            command = v_ref[j] - k_o[j] * (q[j] - q_ref[j]) - k_o[n + j] * (v[j] - v_ref[j])
            u[j] = tau_ff[j] + self.design.velocity_gain[row] * (command - v[j])
        return u


def linear_closed_loop(
    design: FrontalDesign, dyn, posture_rad: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the loop ``DesignedFrontalController`` closes, linearized at the balanced
    single-stance ``posture_rad`` of ``dyn``'s model (``frontal_design.linear_single_stance``):
    states (dq, dv, the four motors, the muscles c_p, the design's continuous controller),
    input the patient's hip intention C_o [N m] (EMG and, through the muscle lag, on the
    hips), output the free foot's (y, z) [m]; the held joints with the LQR's diagonal loop."""
    from exotraj.control.frontal_design import design_single_stance, linear_single_stance

    q0 = np.asarray(posture_rad, dtype=float)
    n = dyn.model.nv
    act = np.arange(1, n)
    a_p, b_p, _ = linear_single_stance(dyn, q0, act)
    lqr = design_single_stance(dyn, q0, act)
    na, nc = len(act), design.A.shape[0]
    k_v = np.r_[design.velocity_gain_nms_rad, lqr.velocity_gain[len(HIPS) :]]
    roll = list(ROLL_JOINTS)
    meas = np.zeros((6, 2 * n))  # the design's theta_error and theta_dot_meas
    meas[:3, roll] = np.eye(3)
    meas[3:, [n + j for j in roll]] = np.eye(3)
    # Velocity commands: hips from the controller, held joints from their own errors.
    cmd_x, cmd_c, cmd_u = np.zeros((na, 2 * n)), np.zeros((na, nc)), np.zeros((na, 2))
    cmd_x[:2], cmd_c[:2], cmd_u[:2] = design.D[:, 2:] @ meas, design.C, design.D[:, :2]
    for row, j in enumerate(act):
        if j not in ROLL_JOINTS:
            cmd_x[row, j] = -lqr.outer_gain[row, j]
            cmd_x[row, n + j] = -lqr.outer_gain[row, n + j]
    speed = np.zeros((na, 2 * n))
    speed[np.arange(na), n + act] = 1.0
    t_m, t_c = dyn.motor_time_constant_s, design.muscle_time_constant_s
    sizes = (2 * n, na, 2, nc)
    edges = np.cumsum((0,) + sizes)
    x, m, c, k = (slice(edges[i], edges[i + 1]) for i in range(4))
    a = np.zeros((edges[-1], edges[-1]))
    b = np.zeros((edges[-1], 2))
    a[x, x], a[x, m], a[x, c] = a_p, b_p, b_p[:, :2]
    a[m, x] = k_v[:, None] * (cmd_x - speed) / t_m
    a[m, m] = -np.eye(na) / t_m
    a[m, k] = k_v[:, None] * cmd_c / t_m
    b[m] = k_v[:, None] * cmd_u / t_m
    a[c, c], b[c] = -np.eye(2) / t_c, np.eye(2) / t_c
    a[k, x], a[k, k], b[k] = design.B[:, 2:] @ meas, design.A, design.B[:, :2]
    out = np.zeros((2, edges[-1]))
    out[:, x] = np.hstack([dyn.foot_jacobian(q0)[1:3], np.zeros((2, n))])
    return a, b, out
