"""The sagittal extended systems of Fig. 6 (admittance) and Fig. 7 (impedance).

Reading of the block diagram of Fig. 6 ([0046]-[0058]), in the joint space of the Pinocchio
linearization (the patent's link-attitude form J q'' + beta q' - mgb q = B (C_m + C_o) is the
same plant multiplied by M^T, see ``exotraj.model.linear_plant``):

- patient dynamics (block 30): the muscle turns the intended torque C_o into the applied torque
  c_p with a first-order lag, tau_musc c_p' = C_o - c_p. The EMG y_o measures the intention:
  y_o = C_o + n_o (the electrical activity precedes the force by the muscle's response time,
  which is what makes the feedforward useful).
- viscoElasticity (block 31): beta_o theta_o' + k_o theta_o = c_p, theta_o the desired patient
  deflection per joint ([0044], [0049]-[0050]).
- blocks 32-34: the admittance error theta - theta_ref - theta_o is weighted by
  W = h / (s + lambda): x_w' = -lambda x_w + h (theta - theta_ref - theta_o), z_e = x_w. The
  patent names this output z_e when driven by C_o (admittance sensitivity) and z_e1 when driven
  by the torque disturbances t (loop gain, disturbance rejection): one output, two objectives,
  so the closed-loop transfers C_o -> z_e and t -> z_e are both inside the norm.
- motor dynamics (block 35): T_m tau_m' = u - tau_m, u the torque command [N m].
- blocks 36-41: M_0 theta'' = tau_m + c_p + t - D theta' - K theta - tau_D w_1, and
  z_1 = (delta / tau_D) M_0 theta''_f with theta''_f = omega_1 / (s + omega_1) theta''
  (delta = inertia_uncertainty, tau_D the uncertainty torque scale). Closing w_1 = Delta z_1
  gives (M_0 + delta M_0 Delta F(s)) theta'' = ...: Delta a scalar in [-1, 1] is the mass
  matrix scaled 0.7..1.3 over the band of F. This is the additive reading of
  J(Delta)^-1 = (I + J_d Delta)^-1 J_0^-1 with J_d w_1 entering before J_0^-1, as drawn, with
  J_d = delta M_0 split as (tau_D) (delta M_0 / tau_D), a D-scaling that commutes with the
  scalar Delta (see ``DesignRequirements``).
- z_u = W_u(s) u = u / B + tau_m' / R: the control activity caused by the noises (z_u1..3 of
  [0048]), the command against the actuator budget B (the motor limits) and the motor torque
  rate tau_m' = (u - tau_m) / T_m against the rate budget R (``DesignRequirements.
  torque_rate_budget_nm_s``). From the motor state this needs no new state:
  W_u(s) = 1 / B + s / (R (T_m s + 1)), i.e. B [N m] below R / B (~37 rad/s at the ankle of
  the default patient, R = 11 kN m/s), R T_m (~110 N m) above the motor bandwidth 1 / T_m.
  Why: a torque tau at the ankle moves the ZMP by tau / (m g) at once, so the high-frequency
  torque a stiff feedback puts on the encoder noise and on fast errors shakes the ZMP, while
  B = 300 N m, the motor limit, priced it as if it were free (the NLP then reached ankle
  gains of -3.7e4 N m/rad and -5.1e3 N m s/rad, and lost 6-15 mm of ZMP margin over the
  standing and sit-stand exercises against the balanced truncation; measured in
  ``exotraj.design.synthesis``). R = inf gives back z_u = u / B.
- measurements: y = [y_o (EMG, [N m]), theta - theta_ref + n_theta [rad], theta' + n_v
  [rad/s]]; the feedback block of Fig. 4 sees the tracking error, the feedforward the EMG.

Fig. 7 (impedance, [0060]-[0061]) replaces blocks 31-32 by the impedance k_o (theta - theta_ref)
+ beta_o theta' and weights the torque error c_p - k_o (theta - theta_ref) - beta_o theta' by
W / k_o, so that z_e is the same relative error as in the admittance form.

Every disturbance enters scaled by its physical size (``DesignRequirements``), so the unit ball
of w is the set of signals the design must handle; gamma <= 1 meets every specification.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.arrays import read_only
from exotraj.design.requirements import DesignRequirements, Requirements
from exotraj.errors import DesignError
from exotraj.model.linear_plant import JointSpacePlant

__all__ = ["ExtendedSystem", "build_extended_system"]

FORMS = ("admittance", "impedance")


@dataclass(frozen=True, slots=True)
class ExtendedSystem:
    """The generalized plant P: x' = A x + B [w; u], [z; y] = C x + D [w; u].

    Inputs are the scaled disturbances w (unit size) then the motor commands u [N m]; outputs
    the objectives z then the measurements y. ``*_names`` name every channel; ``groups`` maps
    a channel group ("C_o", "n_o", "n", "w_1", "t", "theta_ref", "u", "z_e", "z_1", "z_u",
    "y_o", "theta_error", "theta_dot_meas") to its (start, stop) indices in its own vector.
    ``input_scale`` holds the physical size of each w channel (w = physical / scale).
    """

    form: str
    plant: JointSpacePlant
    requirements: Requirements
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    n_w: int
    n_z: int
    groups: tuple[tuple[str, int, int], ...]
    state_groups: tuple[tuple[str, int, int], ...]
    input_scale: np.ndarray

    def __post_init__(self) -> None:
        for name in ("A", "B", "C", "D", "input_scale"):
            object.__setattr__(self, name, read_only(getattr(self, name)))
        n_x, n_in, n_out = self.A.shape[0], self.B.shape[1], self.C.shape[0]
        if self.B.shape[0] != n_x or self.C.shape[1] != n_x or self.D.shape != (n_out, n_in):
            raise DesignError("extended system: inconsistent A, B, C, D shapes")

    @property
    def n_u(self) -> int:
        return self.B.shape[1] - self.n_w

    @property
    def n_y(self) -> int:
        return self.C.shape[0] - self.n_z

    def group(self, name: str) -> slice:
        """The slice of channel group ``name`` in its own vector (w, u, z or y)."""
        for key, start, stop in self.groups:
            if key == name:
                return slice(start, stop)
        raise DesignError(f"unknown channel group {name!r}: expected one of "
                          f"{[g[0] for g in self.groups]}")

    def state_group(self, name: str) -> slice:
        """The slice of state group ``name`` ("theta", "theta_dot", "motor", "muscle",
        "theta_o" (admittance form only), "weight", "accel_filter")."""
        for key, start, stop in self.state_groups:
            if key == name:
                return slice(start, stop)
        raise DesignError(f"unknown state group {name!r}: expected one of "
                          f"{[g[0] for g in self.state_groups]}")

    def partition(self) -> tuple[np.ndarray, ...]:
        """(A, B1, B2, C1, C2, D11, D12, D21, D22) of the standard H-infinity problem."""
        w, z = self.n_w, self.n_z
        return (self.A, self.B[:, :w], self.B[:, w:], self.C[:z], self.C[z:],
                self.D[:z, :w], self.D[:z, w:], self.D[z:, :w], self.D[z:, w:])


class _Builder:
    """Fills A, B, C, D block by block from named groups of states and channels."""

    def __init__(self, groups: dict[str, list[tuple[str, int]]], n: int) -> None:
        self.index: dict[str, dict[str, slice]] = {}
        self.names: dict[str, list[str]] = {}
        for kind, items in groups.items():
            start, self.index[kind], self.names[kind] = 0, {}, []
            for name, size in items:
                self.index[kind][name] = slice(start, start + size)
                self.names[kind] += [f"{name}_{i}" for i in range(size)]
                start += size
        sizes = {k: len(v) for k, v in self.names.items()}
        self.A = np.zeros((sizes["x"], sizes["x"]))
        self.B = np.zeros((sizes["x"], sizes["w"] + sizes["u"]))
        self.C = np.zeros((sizes["z"] + sizes["y"], sizes["x"]))
        self.D = np.zeros((sizes["z"] + sizes["y"], sizes["w"] + sizes["u"]))
        self.n_w, self.n_z = sizes["w"], sizes["z"]

    def _rows(self, name: str) -> tuple[str, slice]:
        kind = "x" if name in self.index["x"] else ("z" if name in self.index["z"] else "y")
        sl = self.index[kind][name]
        if kind == "y":
            sl = slice(sl.start + self.n_z, sl.stop + self.n_z)
        return kind, sl

    def add(self, row: str, col: str, value: np.ndarray) -> None:
        kind, rows = self._rows(row)
        if col in self.index["x"]:
            (self.A if kind == "x" else self.C)[rows, self.index["x"][col]] += value
            return
        cols = self.index["w"].get(col)
        if cols is None:
            u = self.index["u"][col]
            cols = slice(u.start + self.n_w, u.stop + self.n_w)
        (self.B if kind == "x" else self.D)[rows, cols] += value


def add_mechanics(bld: _Builder, accel: dict[str, np.ndarray], n: int, omega_1_rad_s: float,
                  z1_gain: np.ndarray) -> None:
    """theta' = theta_dot, theta'' = sum of ``accel[col]`` x col; the filtered acceleration
    a_f' = omega_1 (theta'' - a_f) and z_1 = ``z1_gain`` a_f (the dynamic uncertainty)."""
    eye = np.eye(n)
    bld.add("theta", "theta_dot", eye)
    for col, value in accel.items():
        bld.add("theta_dot", col, value)
        bld.add("accel_filter", col, omega_1_rad_s * value)
    bld.add("accel_filter", "accel_filter", -omega_1_rad_s * eye)
    bld.add("z_1", "accel_filter", z1_gain)


def scaled_system(bld: _Builder, form: str, plant: JointSpacePlant, requirements: object,
                  input_scale: np.ndarray) -> ExtendedSystem:
    """The ``ExtendedSystem`` of what ``bld`` holds, with its channel and state groups."""
    groups = []
    for kind in ("w", "u", "z", "y"):
        groups += [(name, sl.start, sl.stop) for name, sl in bld.index[kind].items()]
    return ExtendedSystem(
        form=form, plant=plant, requirements=requirements,  # type: ignore[arg-type]
        A=bld.A, B=bld.B, C=bld.C, D=bld.D,
        state_names=tuple(bld.names["x"]), input_names=tuple(bld.names["w"] + bld.names["u"]),
        output_names=tuple(bld.names["z"] + bld.names["y"]), n_w=bld.n_w, n_z=bld.n_z,
        groups=tuple(groups),
        state_groups=tuple((k, sl.start, sl.stop) for k, sl in bld.index["x"].items()),
        input_scale=input_scale)


def _sagittal_layout(n: int, form: str, with_ref: bool) -> _Builder:
    """The state and channel groups of Fig. 6 / Fig. 7 (theta_o in the admittance form only)."""
    states = [("theta", n), ("theta_dot", n), ("motor", n), ("muscle", n)]
    states += [("theta_o", n)] if form == "admittance" else []
    states += [("weight", n), ("accel_filter", n)]
    w_groups = [("C_o", n), ("n_o", n), ("n", 2 * n), ("w_1", n), ("t", n)]
    w_groups += [("theta_ref", n)] if with_ref else []
    return _Builder({"x": states, "w": w_groups, "u": [("u", n)],
                     "z": [("z_e", n), ("z_1", n), ("z_u", n)],
                     "y": [("y_o", n), ("theta_error", n), ("theta_dot_meas", n)]}, n)


def _add_motor_and_muscle(bld: _Builder, plant: JointSpacePlant,
                          req: DesignRequirements) -> None:
    """The motor lag tau_m' = (u - tau_m) / T_m and the muscle lag of the patient's torque."""
    eye = np.eye(plant.n_joints)
    bld.add("motor", "motor", -eye / plant.motor_time_constant_s)
    bld.add("motor", "u", eye / plant.motor_time_constant_s)
    bld.add("muscle", "muscle", -eye / req.muscle_time_constant_s)
    bld.add("muscle", "C_o", np.diag(req.patient_torque_nm) / req.muscle_time_constant_s)


def _add_weighted_error(bld: _Builder, form: str, req: DesignRequirements, ref: np.ndarray,
                        with_ref: bool) -> None:
    """x_w' = -lambda x_w + h e, e the admittance error (theta - theta_o) or the impedance
    error (a torque relative to k_o); z_e = x_w."""
    eye = np.eye(req.n_joints)
    k_o, b_o = np.diag(req.stiffness_nm_rad), np.diag(req.viscosity_nms_rad)
    h = np.diag(req.weight_gain)
    bld.add("weight", "weight", -req.weight_bandwidth_rad_s * eye)
    if form == "admittance":
        b_inv = np.linalg.inv(b_o)
        bld.add("theta_o", "theta_o", -b_inv @ k_o)
        bld.add("theta_o", "muscle", b_inv)
        bld.add("weight", "theta", h)
        bld.add("weight", "theta_o", -h)
        if with_ref:
            bld.add("weight", "theta_ref", -h @ ref)
    else:
        h_t = h @ np.linalg.inv(k_o)  # a torque error relative to k_o: same scale as above
        bld.add("weight", "muscle", h_t)
        bld.add("weight", "theta", -h_t @ k_o)
        bld.add("weight", "theta_dot", -h_t @ b_o)
        if with_ref:
            bld.add("weight", "theta_ref", h_t @ k_o @ ref)
    bld.add("z_e", "weight", eye)


def _add_costs(bld: _Builder, plant: JointSpacePlant, req: DesignRequirements) -> None:
    """z_u: the motor command against its budget, plus the motor torque rate
    tau_m' = (u - tau_m) / T_m against its budget (W_u(s), see above)."""
    bld.add("z_u", "u", np.diag(1.0 / req.actuator_budget_nm))
    rate = 1.0 / (req.torque_rate_budget_nm_s * plant.motor_time_constant_s)
    bld.add("z_u", "u", np.diag(rate))
    bld.add("z_u", "motor", -np.diag(rate))


def _add_measurements(bld: _Builder, req: DesignRequirements, ref: np.ndarray,
                      with_ref: bool) -> None:
    """y = [y_o, theta - theta_ref + n_theta, theta' + n_v]."""
    n = req.n_joints
    eye = np.eye(n)
    bld.add("y_o", "C_o", np.diag(req.patient_torque_nm))
    bld.add("y_o", "n_o", np.diag(req.emg_noise_nm))
    bld.add("theta_error", "theta", eye)
    bld.add("theta_error", "n", np.hstack([req.position_noise_rad * eye, np.zeros((n, n))]))
    if with_ref:
        bld.add("theta_error", "theta_ref", -ref)
    bld.add("theta_dot_meas", "theta_dot", eye)
    bld.add("theta_dot_meas", "n", np.hstack([np.zeros((n, n)), req.velocity_noise_rad_s * eye]))


def build_extended_system(plant: JointSpacePlant, requirements: DesignRequirements,
                          form: str = "admittance") -> ExtendedSystem:
    """The sagittal extended system of Fig. 6 (``form="admittance"``) or Fig. 7 ("impedance")."""
    if form not in FORMS:
        raise DesignError(f"form = {form!r}: expected one of {FORMS}")
    n, req = plant.n_joints, requirements
    if req.n_joints != n:
        raise DesignError(f"requirements are for {req.n_joints} joints, the plant has {n} "
                          f"{plant.joint_names}")
    m0_inv = np.linalg.inv(plant.mass_matrix)
    tau_d = req.uncertainty_torque_nm
    with_ref = req.reference_range_rad > 0
    ref = req.reference_range_rad * np.eye(n)
    bld = _sagittal_layout(n, form, with_ref)
    accel = {"theta": -m0_inv @ plant.gravity_stiffness, "theta_dot": -m0_inv @ plant.damping,
             "motor": m0_inv, "muscle": m0_inv,
             "t": m0_inv @ np.diag(req.torque_disturbance_nm), "w_1": -m0_inv * tau_d}
    add_mechanics(bld, accel, n, req.uncertainty_bandwidth_rad_s,
                  req.inertia_uncertainty / tau_d * plant.mass_matrix)
    _add_motor_and_muscle(bld, plant, req)
    _add_weighted_error(bld, form, req, ref, with_ref)
    _add_costs(bld, plant, req)
    _add_measurements(bld, req, ref, with_ref)
    scale = np.concatenate([req.patient_torque_nm, req.emg_noise_nm,
                            np.full(n, req.position_noise_rad),
                            np.full(n, req.velocity_noise_rad_s), np.full(n, tau_d),
                            req.torque_disturbance_nm]
                           + ([np.full(n, req.reference_range_rad)] if with_ref else []))
    return scaled_system(bld, form, plant, req, scale)
