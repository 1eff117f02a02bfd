"""The primary closed loop of Fig. 4 ([0030]-[0037]): a discrete 2-DOF controller at 1 kHz.

The interface is the robust design's: a ``DiscreteController`` is a discrete state space

    x_{k+1} = A x_k + B w_k,      y_k = C x_k + D w_k,

with inputs w = [y_o, theta_ref - theta, theta'_ref - theta'] (the EMG measure of the patient
torque per joint [N m], the joint-angle error [rad], the joint-velocity error [rad/s], each in
joint order) and outputs y = [u_m, theta_o] (the motor torque commands [N m] and the compliant
offset the controller lets the patient make [rad], the desired admittance's response to y_o).
``theta_o`` is an output because the postural loop must account for it ([0111]; see
``exotraj.control.sagittal.posture``): a designed controller outputs its own model of the offset.

``design_admittance_controller`` builds the DEFAULT primary law, used until the robust
H-infinity controller of ``exotraj.design`` is ready; that designed controller will replace it
through this same interface (same inputs, same outputs, same sample time). The default is:

- an admittance filter per joint, J_v theta_o'' + beta_o theta_o' + k_o theta_o = y_o, the
  desired visco-elastic reaction of [0044] with a small virtual inertia J_v = beta_o^2 / (4 k_o)
  (critically damped: the bare 1/(k_o + beta_o s) passes EMG noise and steps straight into the
  reference, which at the ankle is violent);
- EMG cancellation -y_o (the patient's torque is measured, so the motors need not fight it);
- a stiff MIMO PD on the error to theta_ref + theta_o: u = K_p (e + theta_o) + K_d (e' +
  theta_o'), K_p = M_0 omega^2 - K_0, K_d = 2 zeta omega M_0 - D_0 (M_0 the mass matrix, K_0
  the gravity stiffness, D_0 the damping), placing the error poles of the linear plant at
  omega, zeta where M_0, K_0 are taken: at ``design_posture_rad`` (standing by default), or
  the MEAN of the plants linearized at ``design_postures_rad``; the simulation designs it
  over standing and the exercise's most crouched keyframe (the seated squat (25, -100, 120)
  deg of the sit-stand exercises; the standing exercises keep the standing design). Why the
  mean: M(theta) and the gravity stiffness change much from standing to crouching: a PD
  designed standing leaves the crouched "sink" mode (ankle, knee, hip ~ -0.45 : 1 : -0.7,
  the hips going down with the trunk kept) at 3.8 rad/s with zeta = 0.13 in the seated
  squat, 3.9 rad/s / 0.16 in the chair-corrected posture (28, -88, 91) deg: inside the
  postural loop's band (~4 rad/s), where the small-gain test of ``exotraj.control.sagittal.posture``
  fails (1.22 at the seated squat's z_c = 0.63 m). In the chair_posture scenario that mode
  took the joints 6 / 14 / 10 deg (ankle / knee / hip) away from the commanded posture, the
  ankle 4.9 deg past its +30 deg range end, while the same loop fed that commanded
  trajectory as a reference tracked it within 0.15 deg. The mean design keeps every error
  pole at zeta >= 0.63 (the least damped: 8.9 rad/s, seated squat) and >= 6.5 rad/s (a real
  one, standing) over standing, the lean (20, -60, 100), the seated squat and the
  chair-corrected postures (``tests/control/test_primary.py``);
- outside the LTI part, ``ReferenceFeedforward``: the inverse dynamics of the commanded posture
  (gravity and the reference's inertia and damping torques), the reference's degree of freedom.

Everything is discretized exactly (zero-order hold) at ``dt_s``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin
import scipy.signal

from exotraj.control.interface import Measurement, Reference
from exotraj.errors import DesignError
from exotraj.model import FastFunction, Robot, SymbolicModel, linearize

__all__ = [
    "AdmittanceDesign",
    "ControllerRunner",
    "DiscreteController",
    "DiscreteLaw",
    "ReferenceFeedforward",
    "design_admittance_controller",
    "pd_gains",
]


def _frozen(a: np.ndarray, name: str, shape: tuple[int, int]) -> np.ndarray:
    arr = np.array(a, dtype=float)
    if arr.shape != shape or not np.all(np.isfinite(arr)):
        raise DesignError(f"DiscreteController.{name}: expected a finite {shape} array, "
                          f"got shape {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class DiscreteController:
    """A discrete LTI controller x+ = A x + B w, y = C x + D w sampled every ``dt_s`` [s].

    For the primary loop the inputs are ``[<joint>_emg_nm..., <joint>_error_rad...,
    <joint>_error_rad_s...]`` and the outputs ``[<joint>_motor_cmd_nm...,
    <joint>_offset_rad...]`` (module docstring).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt_s: float
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]

    def __post_init__(self) -> None:
        ni, no = len(self.input_names), len(self.output_names)
        ns = np.shape(self.A)[0] if np.ndim(self.A) == 2 else -1
        object.__setattr__(self, "A", _frozen(self.A, "A", (ns, ns)))
        object.__setattr__(self, "B", _frozen(self.B, "B", (ns, ni)))
        object.__setattr__(self, "C", _frozen(self.C, "C", (no, ns)))
        object.__setattr__(self, "D", _frozen(self.D, "D", (no, ni)))
        object.__setattr__(self, "input_names", tuple(self.input_names))
        object.__setattr__(self, "output_names", tuple(self.output_names))
        if not (np.isfinite(self.dt_s) and self.dt_s > 0):
            raise DesignError(f"DiscreteController.dt_s = {self.dt_s!r}: expected > 0 [s]")
        object.__setattr__(self, "dt_s", float(self.dt_s))

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def spectral_radius(self) -> float:
        """Largest |eigenvalue| of A (< 1: the controller alone is stable)."""
        return float(np.max(np.abs(np.linalg.eigvals(self.A)))) if self.n_states else 0.0


class ControllerRunner:
    """Steps a ``DiscreteController`` (and optionally a variant for the inhibited mode).

    Write the inputs into ``inputs`` (a view), call ``step()``: it returns the outputs (a view,
    overwritten by the next call) and advances the state. ``set_inhibition(s)`` blends the
    nominal (s = 0) and inhibited (s = 1) matrices, [A B; C D](s) = (1 - s) G_0 + s G_1: both
    variants share the meaning of their state, so a smooth s changes the law smoothly (to
    O(dt^2), the blend of two zero-order-hold discretizations is the discretization of the
    blended continuous law). One matrix product per step; the blend is recomputed only while
    s moves.
    """

    def __init__(self, nominal: DiscreteController,
                 inhibited: DiscreteController | None = None) -> None:
        if inhibited is not None and (inhibited.A.shape != nominal.A.shape
                                      or inhibited.D.shape != nominal.D.shape):
            raise DesignError("the inhibited controller must have the nominal one's shapes")
        self.nominal = nominal
        ns = nominal.n_states
        self._ns = ns
        self._g_nominal = np.block([[nominal.A, nominal.B], [nominal.C, nominal.D]])
        other = inhibited or nominal
        self._g_inhibited = np.block([[other.A, other.B], [other.C, other.D]])
        self._g_difference = self._g_inhibited - self._g_nominal
        self._g_blend = self._g_nominal.copy()
        self._g = self._g_nominal
        self._xw = np.zeros(ns + nominal.B.shape[1])
        self._result = np.zeros(self._g.shape[0])
        self.outputs = self._result[ns:]
        self.inputs = self._xw[ns:]
        self._state, self._next_state = self._xw[:ns], self._result[:ns]
        self.inhibition = 0.0

    def reset(self) -> None:
        self._xw[:] = 0.0
        self.set_inhibition(0.0)

    @property
    def state(self) -> np.ndarray:
        return self._xw[: self._ns]

    def set_inhibition(self, level: float) -> None:
        """The inhibition level s in 0..1 (clipped) of the next steps."""
        level = min(max(float(level), 0.0), 1.0)
        if level == self.inhibition:
            return
        self.inhibition = level
        if level == 0.0:
            self._g = self._g_nominal
        elif level == 1.0:
            self._g = self._g_inhibited
        else:
            np.multiply(self._g_difference, level, out=self._g_blend)
            self._g_blend += self._g_nominal
            self._g = self._g_blend

    def step(self) -> np.ndarray:
        np.dot(self._g, self._xw, out=self._result)
        self._state[...] = self._next_state
        return self.outputs


class DiscreteLaw:
    """A primary-loop ``DiscreteController`` (with its optional inhibited variant) as an
    ``exotraj.control.interface.Controller``: w = [y_o, theta_ref - theta, theta'_ref -
    theta'] from the measurement and the reference, u = u_m + the reference's feedforward
    [N m]. The inhibitor's level blends the inhibited variant in, or without one ramps the
    EMG input down (as the simulator does for exotraj's laws). The law's compliant offset
    theta_o (its second output) is not added to the feedforward's posture here: that needs
    the model (``ReferenceFeedforward``), which the simulator's own path for these laws uses.
    """

    def __init__(self, nominal: DiscreteController,
                 inhibited: DiscreteController | None = None) -> None:
        self._runner = ControllerRunner(nominal, inhibited)
        self._has_variant = inhibited is not None
        self._n = len(nominal.output_names) // 2
        if len(nominal.input_names) != 3 * self._n:
            raise DesignError(f"DiscreteLaw: {len(nominal.input_names)} inputs and "
                              f"{len(nominal.output_names)} outputs: expected the primary "
                              "loop's 3 n inputs and 2 n outputs")

    @property
    def dt_s(self) -> float:
        """The sample time the law was discretised at [s]."""
        return self._runner.nominal.dt_s

    def reset(self) -> None:
        self._runner.reset()

    def step(self, measurement: Measurement, reference: Reference) -> np.ndarray:
        n, runner = self._n, self._runner
        emg = measurement.emg_nm
        if self._has_variant:
            runner.set_inhibition(measurement.inhibition)
        else:
            emg = emg * (1.0 - measurement.inhibition)
        runner.inputs[:n] = emg
        runner.inputs[n:2 * n] = reference.angle_rad - measurement.angle_rad
        runner.inputs[2 * n:] = reference.velocity_rad_s - measurement.velocity_rad_s
        return runner.step()[:n] + reference.feedforward_nm


@dataclass(frozen=True, slots=True)
class AdmittanceDesign:
    """Settings of the default primary law (module docstring).

    bandwidth_rad_s: omega of the error poles [rad/s] (well below the 100 rad/s of the 10 ms
    motor lag, well above the postural loop's ~4 rad/s); damping_ratio: zeta;
    design_posture_rad: the posture where M_0, K_0 are taken [rad] (None: standing);
    design_postures_rad: if given, M_0, K_0 are the MEAN of the plants at these postures
    [rad] (module docstring; ``exotraj.simulation`` passes standing and the exercise's most
    crouched keyframe); dt_s: sample time [s]; motor_time_constant_s: the device's motor lag
    T [s] (``Exoskeleton.motor_time_constant_s``; ``exotraj.simulation`` passes its problem's):
    the plants' lag, with which the PD's error loop must stay stable (``lagged_loop_abscissa``).
    """

    bandwidth_rad_s: float = 12.0
    damping_ratio: float = 0.9
    design_posture_rad: tuple[float, ...] | None = None
    dt_s: float = 1e-3
    design_postures_rad: tuple[tuple[float, ...], ...] = ()
    motor_time_constant_s: float = 0.01

    def __post_init__(self) -> None:
        postures = tuple(tuple(float(a) for a in p) for p in self.design_postures_rad)
        if postures and (len({len(p) for p in postures}) != 1
                         or not np.all(np.isfinite(postures))):
            raise DesignError("AdmittanceDesign.design_postures_rad: expected finite postures "
                              f"of one length, got {self.design_postures_rad!r}")
        object.__setattr__(self, "design_postures_rad", postures)
        for name in ("bandwidth_rad_s", "damping_ratio", "dt_s", "motor_time_constant_s"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise DesignError(f"AdmittanceDesign.{name} = {value!r}: expected > 0")


def lagged_loop_abscissa(robot: Robot, design: AdmittanceDesign, kp: np.ndarray,
                         kd: np.ndarray) -> float:
    """The largest real part [1/s] of the PD's error loop over the design postures with the
    motor lag T between command and torque: theta'' = M^-1 (tau_m - K_0 theta - D_0 theta'),
    T tau_m' = -K_p theta - K_d theta' - tau_m. Without the lag its poles are at omega, zeta;
    the lag destabilizes it well before the gravity-free bound omega T < 2 zeta (Routh), since
    the gravity stiffness acts at once while its cancellation in K_p comes one lag late."""
    n, lag = robot.nq, design.motor_time_constant_s
    eye, zero = np.eye(n), np.zeros((n, n))
    worst = -np.inf
    for posture in _design_postures(design):
        plant = linearize(robot, posture, lag)
        m_inv = np.linalg.inv(plant.mass_matrix)
        a = np.block([[zero, eye, zero],
                      [-m_inv @ plant.gravity_stiffness, -m_inv @ plant.damping, m_inv],
                      [-kp / lag, -kd / lag, -eye / lag]])
        worst = max(worst, float(np.max(np.linalg.eigvals(a).real)))
    return worst


def _names(robot: Robot) -> tuple[tuple[str, ...], tuple[str, ...]]:
    j = robot.joint_names
    inputs = tuple(f"{n}_emg_nm" for n in j) + tuple(f"{n}_error_rad" for n in j) + tuple(
        f"{n}_error_rad_s" for n in j)
    outputs = tuple(f"{n}_motor_cmd_nm" for n in j) + tuple(f"{n}_offset_rad" for n in j)
    return inputs, outputs


def _design_postures(design: AdmittanceDesign) -> list[np.ndarray | None]:
    if design.design_postures_rad:
        return [np.array(p) for p in design.design_postures_rad]
    return [None if design.design_posture_rad is None
            else np.array(design.design_posture_rad, dtype=float)]


def pd_gains(robot: Robot, design: AdmittanceDesign) -> tuple[np.ndarray, np.ndarray]:
    """K_p [N m/rad] and K_d [N m s/rad] placing the linear error poles at omega, zeta."""
    plants = [linearize(robot, posture, design.motor_time_constant_s)
              for posture in _design_postures(design)]
    mass = np.mean([plant.mass_matrix for plant in plants], axis=0)
    stiffness = np.mean([plant.gravity_stiffness for plant in plants], axis=0)
    w, z = design.bandwidth_rad_s, design.damping_ratio
    kp = mass * w**2 - stiffness
    kd = 2.0 * z * w * mass - plants[0].damping
    return kp, kd


def design_admittance_controller(
    robot: Robot,
    stiffness_nm_rad: np.ndarray,
    viscosity_nms_rad: np.ndarray,
    design: AdmittanceDesign | None = None,
) -> DiscreteController:
    """The default primary law for the joints of ``robot`` with the per-joint compliance
    k_o = ``stiffness_nm_rad`` [N m/rad], beta_o = ``viscosity_nms_rad`` [N m s/rad]."""
    design = design or AdmittanceDesign()
    n = robot.nq
    k = np.asarray(stiffness_nm_rad, dtype=float)
    beta = np.asarray(viscosity_nms_rad, dtype=float)
    if k.shape != (n,) or beta.shape != (n,) or np.any(k <= 0) or np.any(beta <= 0):
        raise DesignError(f"compliance: expected {n} positive stiffnesses and viscosities, "
                          f"got {k!r}, {beta!r}")
    j_v = beta**2 / (4.0 * k)
    eye, zero = np.eye(n), np.zeros((n, n))
    a = np.block([[zero, eye], [np.diag(-k / j_v), np.diag(-beta / j_v)]])
    b = np.block([[zero, zero, zero], [np.diag(1.0 / j_v), zero, zero]])
    kp, kd = pd_gains(robot, design)
    abscissa = lagged_loop_abscissa(robot, design, kp, kd)
    if abscissa >= 0:
        raise DesignError(
            f"the default primary law's error poles ({design.bandwidth_rad_s:g} rad/s, zeta "
            f"{design.damping_ratio:g}) are too fast for the device's "
            f"{design.motor_time_constant_s:g} s motor lag: with it the error loop has a pole "
            f"at Re s = {abscissa:+.3g} 1/s (unstable); a slower bandwidth or a faster motor")
    c = np.block([[kp, kd], [eye, zero]])
    d = np.block([[-eye, kp, kd], [zero, zero, zero]])
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((a, b, c, d), design.dt_s, method="zoh")
    inputs, outputs = _names(robot)
    return DiscreteController(ad, bd, cd, dd, design.dt_s, inputs, outputs)


def _build_motor_command(robot: Robot) -> ca.Function:
    """``motor_command(w) -> u`` [N m]: the motor command of a sample, the primary law's u_m
    plus the feedforward tau_ff at the commanded posture theta_c = theta_ref + delta +
    theta_o, saturated at the motor limits, u = sat(u_m + RNEA(theta_c, theta'_ref,
    theta''_ref) + D theta'_ref), with w = [theta_ref [rad], theta'_ref [rad/s], theta''_ref
    [rad/s^2], delta [rad], u_m [N m], theta_o [rad]] (6 n; the last 2 n are the primary
    law's outputs y = [u_m, theta_o] as they come)."""
    n = robot.nq
    symbolic = SymbolicModel(robot)
    w = ca.SX.sym("w", 6 * n)
    theta_ref, velocity, acceleration = w[:n], w[n:2 * n], w[2 * n:3 * n]
    delta, motor_cmd, offset = w[3 * n:4 * n], w[4 * n:5 * n], w[5 * n:]
    velocity_sym, acceleration_sym = ca.SX.sym("v", n), ca.SX.sym("a", n)
    rnea = ca.Function("rnea", [symbolic.q, velocity_sym, acceleration_sym],
                       [symbolic.rnea_expr(velocity_sym, acceleration_sym)[0]])
    tau_ff = rnea((theta_ref + delta) + offset, velocity, acceleration)
    command = motor_cmd + tau_ff + ca.DM(robot.damping_nms_rad) * velocity
    limit = ca.DM(robot.max_torque_nm)
    return ca.Function("motor_command", [w], [ca.fmin(ca.fmax(command, -limit), limit)],
                       ["w"], ["u_nm"])


class ReferenceFeedforward:
    """tau_ff = RNEA(theta_c, theta'_ref, theta''_ref) + D theta'_ref [N m]: gravity at the
    commanded posture theta_c plus the reference's inertia, Coriolis and damping torques.

    ``__call__`` gives tau_ff (Pinocchio). For the 1 kHz loop, ``command`` gives the sample's
    saturated motor command with it (``_build_motor_command``) in one buffered CasADi call:
    write [theta_ref, theta'_ref, theta''_ref, delta, u_m, theta_o] into ``inputs``, call
    ``evaluate()``, read ``output`` (a view, overwritten by the next call).
    """

    def __init__(self, robot: Robot) -> None:
        self._model = robot.model
        self._data = robot.model.createData()
        self._damping = np.array(robot.damping_nms_rad)
        fast = FastFunction(_build_motor_command(robot))
        self.inputs, self.output = fast.inputs[0], fast.outputs()[0]
        self.evaluate = fast.evaluate

    def __call__(self, theta_c: np.ndarray, velocity: np.ndarray,
                 acceleration: np.ndarray) -> np.ndarray:
        return pin.rnea(self._model, self._data, theta_c, velocity, acceleration) + \
            self._damping * velocity

    def command(self, theta_ref: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray,
                delta: np.ndarray, motor_cmd: np.ndarray, offset: np.ndarray) -> np.ndarray:
        """sat(u_m + tau_ff(theta_ref + delta + theta_o)) [N m] (a view of ``output``)."""
        self.inputs[:] = np.concatenate([theta_ref, velocity, acceleration, delta, motor_cmd,
                                         offset])
        self.evaluate()
        return self.output
