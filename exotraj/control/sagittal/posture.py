"""The postural-equilibrium loop of Fig. 19 ([0105]-[0116]): COG velocity law, weighted COG
Jacobian pseudo-inverse, and the perturbation delta theta_ref of the joint references.

1. Velocity law ([0105]): x'_des = x'_r + k_x (x_r - x^) - k_z (p_r - p^), from the preview
   reference (x_r, x'_r, p_r) and the estimates (x^, p^) of ``exotraj.control.sagittal.estimator``;
   x_des is its time integral, with anti-windup: x_des is kept within ``x_des_window_m`` of
   x^ (the body cannot follow a target that runs away while the motors saturate) and inside
   the support region shrunk by ``support_margin_m``; when clamped, the integration stops.
2. Perturbation ([0111]), read as closed-loop inverse kinematics on the COMMANDED posture
   theta_c = theta_ref + theta_o + delta (theta_o: the compliant offset the primary loop lets
   the patient make, so the loop corrects what the patient did, [0126]-[0128]):

       delta' = J_W^+ [k_d (x'_des - J (theta'_ref + theta'_o)) + k_p (x_des - COG_x(theta_c))]
                - k_n (I - J_W^+ J) delta,

   with J = d COG_x / d theta at theta_c (corrections reach 25-35 degrees: the Jacobian must
   be that of the perturbed posture), J_W^+ = W^-1 J^T / (J W^-1 J^T + lambda) the weighted,
   damped pseudo-inverse whose weights W enforce the ankle or hip strategy ([0110]), and a
   null-space decay that returns delta to the programmed posture where the COG allows it.
   The literal reading (the absolute x_des through J^+) is a linearization about the
   reference and only works for small, slow corrections; this form converges to
   COG_x(theta_c) = x_des at the rate k_p whatever the size of the correction.
   The feedforward cancels the COG velocity of the whole base motion theta_ref + theta_o,
   the patient's offset rate theta'_o (a backward difference of the offset the primary loop
   returned, 1 ms old) included: without it the patient's own motion was corrected only by
   the k_p term, so the commanded COG lagged it by J theta'_o / k_p (4 mm for the 0.5 rad/s
   at which the 35 N m push turns the soft ankle, ``test_posture``) and the correction
   delta' reached the primary loop's velocity error late. Measured in the ankle push while
   standing (quiet_standing, 35 N m, soft ankle): the ZMP swung from +84 to -85 mm about
   the ankle without it (lost behind the heel, 35 mm beyond the -0.05 m edge), from +48 to
   -48 mm with it. The feedforward needs theta_o to be the offset the primary loop tracks
   (the default law's PD acts on the error to theta_ref + theta_o + delta, its velocity
   theta'_o included); a designed H-infinity law's theta_o is a side model of the desired
   admittance (``exotraj.control.sagittal.designed``: its achieved admittance is ~3 dB off and its
   velocity input does not carry theta'_o), so ``offset_feedforward=False`` leaves it out
   there (measured with the designed pair, a -20 N m ankle push in the lean of
   limits_of_equilibrium: ZMP min -45 mm without, -64 mm, lost, with it).

How the gains were chosen ([0112]). With the primary loop tracking theta_c (x = x_des) and the
cart-table p = x - (z_c/g) x'', the COG error e = x - x_r obeys

    (k_z z_c / g) e'' + e' + (k_x - k_z) e = 0,

so V = (k_x - k_z) e^2 / 2 + (k_z z_c / 2g) e'^2 has V' = -e'^2 <= 0 (LaSalle): the loop is
asymptotically stable iff k_z > 0 and k_x > k_z (``PostureGains`` refuses other values;
flipping the sign of k_z diverges within tens of milliseconds). k_x = 4, k_z = 1.5 give
poles near 4 rad/s (zeta ~0.85 at z_c = 0.9 m); the interaction with the primary loop, whose
tracking is the unmodelled dynamics Delta = T - 1 of this argument, is bounded by the small
gain theorem (``small_gain_margin``: sup |Delta| |L / (1 - L)| < 1), which holds because the
primary loop (error poles >= 6.5 rad/s, zeta >= 0.63 over the sit-stand postures,
``exotraj.control.sagittal.primary``), the CLIK (k_p = 100 /s) and the estimator (~25 rad/s) are
several times faster than the postural poles; the simulations are the "experimental tracking
performance evaluation" of [0112]. (A primary PD designed standing only left a crouched mode
at 3.8 rad/s, zeta 0.13: the test fails there, 1.22 at the seated squat's z_c = 0.63 m, and
in the chair_posture scenario the joints strayed up to 14 deg from theta_c, the ankle past
its range.)
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from exotraj.errors import DesignError
from exotraj.model import GRAVITY_M_S2, FastFunction, Robot, SymbolicModel

__all__ = [
    "STRATEGY_WEIGHTS",
    "PostureGains",
    "PostureLoop",
    "postural_poles",
    "small_gain_margin",
    "weighted_pseudo_inverse",
]

#: Joint weights W of the pseudo-inverse per strategy (ankle, knee, hip order of the sagittal
#: model): a heavy weight makes a joint expensive. "ankle": the correction by the ankle (the
#: body as one inverted pendulum); "hip": by the knees and hips, the ankle left to the patient
#: (Fig. 28-29: the knee and hip correct the erroneous ankle).
STRATEGY_WEIGHTS = {"ankle": (1.0, 10.0, 10.0), "hip": (50.0, 1.0, 1.0)}


@dataclass(frozen=True, slots=True)
class PostureGains:
    """Gains of the postural loop (module docstring).

    k_x_1_s, k_z_1_s: the velocity law [1/s]; clik_gain_1_s: k_p [1/s]; feedforward_gain:
    k_d [-]; null_space_gain_1_s: k_n [1/s]; x_des_window_m, support_margin_m: anti-windup
    [m]; joint_margin_rad: theta_c kept this far inside the joint ranges [rad];
    damping_m2_rad2: lambda of the damped pseudo-inverse [m^2/rad^2].
    """

    k_x_1_s: float = 4.0
    k_z_1_s: float = 1.5
    clik_gain_1_s: float = 100.0
    feedforward_gain: float = 1.0
    null_space_gain_1_s: float = 1.0
    x_des_window_m: float = 0.05
    support_margin_m: float = 0.02
    joint_margin_rad: float = 0.02
    damping_m2_rad2: float = 1e-4

    def __post_init__(self) -> None:
        for name in ("k_x_1_s", "k_z_1_s", "clik_gain_1_s", "x_des_window_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise DesignError(f"PostureGains.{name} = {value!r}: expected > 0")
        if not self.k_x_1_s > self.k_z_1_s:
            raise DesignError(f"PostureGains: k_x = {self.k_x_1_s} must exceed k_z = "
                              f"{self.k_z_1_s} for the postural loop to be stable")


def postural_poles(gains: PostureGains, z_c_m: float) -> np.ndarray:
    """Roots of (k_z z_c/g) s^2 + s + (k_x - k_z) [rad/s]."""
    return np.roots([gains.k_z_1_s * z_c_m / GRAVITY_M_S2, 1.0, gains.k_x_1_s - gains.k_z_1_s])


def small_gain_margin(gains: PostureGains, z_c_m: float, primary_bandwidth_rad_s: float,
                      primary_damping_ratio: float, estimator_bandwidth_rad_s: float) -> float:
    """sup_w |Delta(jw)| |L(jw) / (1 - L(jw))| (< 1: the postural loop stays stable with the
    primary loop's tracking T(s) = w_p^2 / (s^2 + 2 zeta w_p s + w_p^2) x k_p / (s + k_p) in it).

    Delta = T - 1; L(s) = F(s) (k_z - k_x - k_z (z_c/g) s^2) / s is the postural loop from the
    COG to x_des with the estimator as the low-pass F(s) = w_e / (s + w_e).
    """
    w = np.logspace(-2, 4, 4000)
    s = 1j * w
    wp, zp = primary_bandwidth_rad_s, primary_damping_ratio
    t = wp**2 / (s**2 + 2 * zp * wp * s + wp**2) * gains.clik_gain_1_s / (s + gains.clik_gain_1_s)
    f = estimator_bandwidth_rad_s / (s + estimator_bandwidth_rad_s)
    a = z_c_m / GRAVITY_M_S2
    loop = f * (gains.k_z_1_s - gains.k_x_1_s - gains.k_z_1_s * a * s**2) / s
    return float(np.max(np.abs(t - 1.0) * np.abs(loop / (1.0 - loop))))


def weighted_pseudo_inverse(row: np.ndarray, weights: np.ndarray, damping: float) -> np.ndarray:
    """J_W^+ = W^-1 J^T / (J W^-1 J^T + lambda) of a 1 x n Jacobian row (n,) [rad/m]."""
    scaled = row / weights
    return scaled / (float(scaled.dot(row)) + damping)


def _build_clik_step(robot: Robot, gains: PostureGains, inverse_weights: np.ndarray,
                     dt_s: float) -> ca.Function:
    """The joint-space half of a postural step (2. of the module docstring) as one CasADi
    function ``clik_step(u) -> y``, so that the 1 kHz loop makes one call for it.

    u = [theta_ref, theta_o, theta'_b, delta, free, x'_des, x_des] (5 n + 2): the
    reference [rad], the compliant offset [rad], the rate of the base posture theta_ref +
    theta_o [rad/s] (``PostureLoop.advance`` adds the offset's rate), the current
    delta [rad], per joint 1 (0 for a joint held at a range edge), the desired COG velocity
    [m/s] and position [m]. y = [delta+, delta', free+, COG_x(theta_c)] (3 n + 1): the next
    delta [rad], clamped so that theta_c stays inside the joint ranges by the margin, its rate
    [rad/s], the next free flags and the commanded COG [m].
    """
    n = robot.nq
    symbolic = SymbolicModel(robot)
    u = ca.SX.sym("u", 5 * n + 2)
    theta_ref, offset, rate_ref = u[:n], u[n:2 * n], u[2 * n:3 * n]
    delta, free = u[3 * n:4 * n], u[4 * n:5 * n]
    xd_des, x_des = u[5 * n], u[5 * n + 1]
    base = theta_ref + offset
    theta_c = base + delta
    com_x = symbolic.com(theta_c)[0]
    row = symbolic.com_jacobian(theta_c)[0, :].T  # J = d COG_x / d theta at theta_c
    # W^-1 J^T, a joint held at a range edge weighing infinitely (it leaves the correction
    # to the others)
    scaled = row * ca.DM(inverse_weights) * free
    k_n = gains.null_space_gain_1_s
    v_cmd = gains.feedforward_gain * (xd_des - ca.dot(row, rate_ref)) + \
        gains.clik_gain_1_s * (x_des - com_x)
    # delta' = J_W^+ v_cmd - k_n (I - J_W^+ J) delta
    coefficient = (v_cmd + k_n * ca.dot(row, delta)) / (ca.dot(scaled, row)
                                                        + gains.damping_m2_rad2)
    value = delta + dt_s * (coefficient * scaled - k_n * delta)
    # keep theta_c inside the joint ranges (margin): clamp delta
    low = ca.DM(robot.lower_rad + gains.joint_margin_rad) - base
    high = ca.DM(robot.upper_rad - gains.joint_margin_rad) - base
    at_low, at_high = value <= low, value >= high
    new = ca.if_else(at_low, low, ca.if_else(at_high, high, value))
    free_next = ca.if_else(ca.logic_or(at_low, at_high), 0.0, 1.0)
    return ca.Function("clik_step", [u], [ca.vertcat(new, (new - delta) / dt_s, free_next,
                                                     com_x)], ["u"], ["y"])


class PostureLoop:
    """The postural loop for ``robot`` at sample time ``dt_s`` (module docstring);
    ``offset_feedforward``: the patient's offset rate theta'_o in the CLIK's feedforward (for
    a primary law whose PD tracks theta_ref + theta_o + delta, module docstring 2.).

    ``step`` returns (delta [rad], delta' [rad/s]) as views of internal buffers, overwritten
    by the next step. ``advance`` is the same step on sequences of floats, for the 1 kHz
    loop: the velocity law on Python floats, the joint-space part in one call of a buffered
    CasADi function (``_build_clik_step``: ~1 us, where the same n-joint arithmetic costs
    ~0.3 us an operation in NumPy and ~2 us in Python floats).
    """

    def __init__(self, robot: Robot, gains: PostureGains, strategy: str,
                 support_m: tuple[float, float], dt_s: float,
                 offset_feedforward: bool = True) -> None:
        if strategy not in STRATEGY_WEIGHTS:
            raise DesignError(f"strategy = {strategy!r}: expected one of "
                              f"{sorted(STRATEGY_WEIGHTS)}")
        weights = np.array(STRATEGY_WEIGHTS[strategy][: robot.nq], dtype=float)
        if weights.shape != (robot.nq,):
            raise DesignError(f"strategy weights {weights} do not fit {robot.nq} joints")
        self.gains = gains
        n = robot.nq
        lo, hi = support_m
        # what the velocity law reads, unpacked at once (one attribute lookup instead of six)
        self._constants = (float(dt_s), float(gains.k_x_1_s), float(gains.k_z_1_s),
                           float(gains.x_des_window_m), lo + gains.support_margin_m,
                           hi - gains.support_margin_m)
        clik = FastFunction(_build_clik_step(robot, gains, 1.0 / weights, dt_s))
        self._evaluate = clik.evaluate
        # floats go into the input buffer through ``_write`` (memoryview: NumPy's stubs
        # declare ndarray a Buffer only for Python >= 3.12)
        self._u = memoryview(clik.inputs[0])  # type: ignore[arg-type]
        self._y = clik.outputs()[0]
        self._write = struct.Struct(f"{5 * n + 2}d").pack_into
        self._n = n
        self.delta = np.zeros(n)
        self.delta_rate = np.zeros(n)
        self._delta = [0.0] * n
        self._free = [1.0] * n
        self.x_des = 0.0
        self.com_x_commanded = 0.0
        self._offset: list[float] | None = None  # theta_o of the previous step [rad]
        self._offset_feedforward = offset_feedforward

    def reset(self, x_des_m: float) -> None:
        self.delta[:] = 0.0
        self.delta_rate[:] = 0.0
        self._delta = [0.0] * self._n
        self._free = [1.0] * self._n
        self.x_des = x_des_m
        self._offset = None

    def hold(self, x_hat: float, zeros: list[float]) -> tuple[list[float], list[float]]:
        """While a seat holds the patient: no correction, the loop restarted on the COG
        estimate ``x_hat`` [m], so that it resumes without a jump when the seat releases;
        returns (``zeros``, ``zeros``) as (delta, delta')."""
        self.reset(x_hat)
        return zeros, zeros

    def step(self, x_r: float, xd_r: float, p_r: float, x_hat: float, p_hat: float,
             theta_ref: np.ndarray, theta_ref_rate: np.ndarray,
             theta_offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One sample: (delta [rad], delta' [rad/s]) from the preview reference (x_r [m],
        x'_r [m/s], p_r [m]), the estimates (x^, p^) [m], theta_ref [rad], theta'_ref [rad/s]
        and the compliant offset theta_o [rad] (``advance`` on arrays)."""
        delta, rate = self.advance(x_r, xd_r, p_r, x_hat, p_hat, theta_ref.tolist(),
                                   theta_ref_rate.tolist(), theta_offset.tolist())
        self.delta[:] = delta
        self.delta_rate[:] = rate
        return self.delta, self.delta_rate

    def advance(self, x_r: float, xd_r: float, p_r: float, x_hat: float, p_hat: float,
                theta_ref: Sequence[float], theta_ref_rate: Sequence[float],
                theta_offset: Sequence[float]) -> tuple[list[float], list[float]]:
        """``step`` on sequences of floats; returns (delta [rad], delta' [rad/s]) as new lists
        (the arrays ``delta`` and ``delta_rate`` are not updated)."""
        dt, k_x, k_z, window, x_lo, x_hi = self._constants
        xd_des = xd_r + k_x * (x_r - x_hat) - k_z * (p_r - p_hat)
        x_old = self.x_des
        x_new = x_old + dt * xd_des
        lo, hi = x_hat - window, x_hat + window
        if not lo > x_lo:  # lo = max(x_lo, x^ - window)
            lo = x_lo
        if not hi < x_hi:
            hi = x_hi
        if x_new < lo or x_new > hi:  # anti-windup: stop integrating at the bounds
            x_new = min(max(x_new, min(lo, hi)), max(lo, hi))
            xd_des = (x_new - x_old) / dt
        self.x_des = x_new
        # the base posture's rate theta'_ref + theta'_o (module docstring, 2.)
        previous, self._offset = self._offset, list(theta_offset)
        if previous is not None and self._offset_feedforward:
            theta_ref_rate = [r + (o - p) / dt for r, o, p in
                              zip(theta_ref_rate, theta_offset, previous, strict=True)]
        self._write(self._u, 0, *theta_ref, *theta_offset, *theta_ref_rate, *self._delta,
                    *self._free, xd_des, x_new)
        self._evaluate()
        y = self._y.tolist()
        n = self._n
        delta, rate = y[:n], y[n:2 * n]
        self._delta, self._free, self.com_x_commanded = delta, y[2 * n:3 * n], y[3 * n]
        return delta, rate
