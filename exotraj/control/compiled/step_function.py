"""The sagittal 1 kHz control step as ONE CasADi ``Function`` (``build_step_function``):

    exotraj_step(x, m, r) -> (x_next, u, flags, diag)

(vectors: ``exotraj.control.compiled.layout``), the same mathematics as the Python loop's parts
in the loop's order (``exotraj.simulation.sagittal.simulator``, 3.-5.):

1. the COG from the kinematics of the measured angles (``SymbolicModel.com``) and the Kalman
   filter (``CartTableEstimator``: the steady-state gain of the grid point nearest the
   measured COG height, x+ = A_i x + K_i [x_COG, p_meas]);
2. the inhibitor on p^ (``Inhibitor.update``: low-pass, hysteresis, hold, smoothstep ramp),
   frozen while seated;
3. the postural loop (``PostureLoop.advance``: the COG velocity law with its anti-windup, then
   the CLIK step ``_build_clik_step``: the weighted damped pseudo-inverse of the COG Jacobian
   at the commanded posture, the null-space decay, the joint-range clamp); seated, the loop
   holds (delta = 0, restarted on x^);
4. the primary law (``ControllerRunner``: [A B; C D](s) = G_0 + s (G_1 - G_0), exactly G_0 at
   s = 0 and G_1 at s = 1; without a variant the EMG input times 1 - s) on w = [y_o,
   theta_ref + delta - theta_m, theta'_ref + delta' - theta'_m];
5. the feedforward at the commanded posture and the saturation (``_build_motor_command``).

Fault: a non-finite input, or one outside ``input_ranges``, answers u = 0, x_next = x (the
state held) and flags[-1] = 1; the caller's supervisor acts on it (brakes). The ranges are
wide: they flag a broken sensor or a corrupted reference, not a hard exercise.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from exotraj.control.compiled.spec import StepSpec
from exotraj.control.sagittal.estimator import _scheduled_filter
from exotraj.control.sagittal.posture import STRATEGY_WEIGHTS, _build_clik_step
from exotraj.control.sagittal.primary import _build_motor_command
from exotraj.model import GRAVITY_M_S2, SymbolicModel

__all__ = [
    "ANGLE_RANGE_MARGIN_RAD",
    "build_reset_function",
    "build_step_function",
    "initial_state",
    "input_ranges",
]

#: How far outside its joint range a measured or referenced angle may be before it is a
#: fault [rad] (the encoders' range, not the exercise's).
ANGLE_RANGE_MARGIN_RAD = 0.5
#: |velocity| [rad/s], |ZMP| and |COG reference| [m] beyond which an input is a fault.
MAX_SPEED_RAD_S, MAX_DISTANCE_M = 30.0, 2.0
#: |EMG| and |torque| inputs beyond this many motor limits are a fault [-].
MAX_TORQUE_FACTOR = 10.0
#: |theta''_ref| beyond this is a fault [rad/s^2].
MAX_ACCELERATION_RAD_S2 = 1000.0


def input_ranges(spec: StepSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(m_low, m_high, r_low, r_high): the admitted range of every measurement and reference
    slot (module docstring); seated must be 0 or 1 (checked apart)."""
    robot, n = spec.robot, spec.robot.nq
    lo = np.asarray(robot.lower_rad) - ANGLE_RANGE_MARGIN_RAD
    hi = np.asarray(robot.upper_rad) + ANGLE_RANGE_MARGIN_RAD
    speed = np.full(n, MAX_SPEED_RAD_S)
    torque = MAX_TORQUE_FACTOR * np.asarray(robot.max_torque_nm, dtype=float)
    accel = np.full(n, MAX_ACCELERATION_RAD_S2)
    d = MAX_DISTANCE_M
    m_hi = np.concatenate([hi, speed, torque, [d, 1.0]])
    m_lo = np.concatenate([lo, -speed, -torque, [-d, 0.0]])
    r_hi = np.concatenate([[d, d, d], hi, speed, hi, speed, accel, torque])
    r_lo = np.concatenate([[-d, -d, -d], lo, -speed, lo, -speed, -accel, -torque])
    return m_lo, m_hi, r_lo, r_hi


def _admitted(values: ca.SX, low: np.ndarray, high: np.ndarray) -> ca.SX:
    """1 if every value is finite and inside low..high (a NaN fails both comparisons)."""
    ok = ca.SX(1.0)
    for i in range(values.shape[0]):
        ok = ca.logic_and(ok, ca.logic_and(values[i] >= low[i], values[i] <= high[i]))
    return ok


def _estimator(spec: StepSpec, kalman: ca.SX, com_x: ca.SX, zmp: ca.SX,
               com_z: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(x+ [x, x', x''], p^) of ``CartTableEstimator.update``: the grid point i =
    int((z_c - z_0) / step + 0.5) clipped to the grid, its 15 coefficients picked exactly
    (a sum of one coefficient and zeros)."""
    grid = spec.estimator.z_c_grid_m
    grid0, step = float(grid[0]), float(grid[1] - grid[0])
    table = np.array(_scheduled_filter(spec.estimator))
    index = ca.floor((com_z - grid0) / step + 0.5)
    index = ca.fmin(ca.fmax(index, 0.0), float(len(grid) - 1))
    picked = ca.SX.zeros(15)
    for i, row in enumerate(table):
        picked = picked + ca.if_else(index == float(i), ca.DM(row), ca.DM.zeros(15))
    coefficients = ca.reshape(picked, 5, 3).T  # row by row: [a_i0, a_i1, a_i2, k_i0, k_i1]
    inputs = ca.vertcat(kalman, com_x, zmp)
    new = ca.vertcat(*[ca.dot(coefficients[i, :].T, inputs) for i in range(3)])
    return new, new[0] - com_z / GRAVITY_M_S2 * new[2]


def _inhibitor(spec: StepSpec, state: ca.SX, p_hat: ca.SX, active: ca.SX) -> ca.SX:
    """The inhibitor's state [zmp, started, on, count, ramp, level] after ``Inhibitor.update``
    (p^) where ``active`` (not seated), else unchanged."""
    s, dt = spec.inhibition, spec.dt_s
    lo, hi = spec.support_m
    on_lo, on_hi = lo + s.on_margin_m, hi - s.on_margin_m
    off_lo, off_hi = lo + s.off_margin_m, hi - s.off_margin_m
    hold = float(int(round(s.hold_s / dt)))
    rate, alpha = dt / s.ramp_s, 1.0 - float(np.exp(-dt / s.filter_s))
    zmp, started, on, count, ramp, level = (state[i] for i in range(6))
    zmp = ca.if_else(started, zmp + alpha * (p_hat - zmp), p_hat)
    inside_off = ca.logic_and(off_lo < zmp, zmp < off_hi)
    inside_on = ca.logic_and(on_lo < zmp, zmp < on_hi)
    count_on = count + 1.0
    release = ca.logic_and(inside_off, count_on >= hold)
    new_on = ca.if_else(on, ca.if_else(release, 0.0, 1.0), ca.if_else(inside_on, 0.0, 1.0))
    new_count = ca.if_else(on, count_on, ca.if_else(inside_on, count, 0.0))
    rise, fall = ca.logic_and(new_on, ramp < 1.0), ca.logic_and(1 - new_on, ramp > 0.0)
    new_ramp = ca.if_else(rise, ca.fmin(1.0, ramp + rate),
                          ca.if_else(fall, ca.fmax(0.0, ramp - rate), ramp))
    moved = ca.logic_or(rise, fall)
    new_level = ca.if_else(moved, new_ramp * new_ramp * (3.0 - 2.0 * new_ramp), level)
    new = ca.vertcat(zmp, 1.0, new_on, new_count, new_ramp, new_level)
    return ca.if_else(active, new, state)


def _velocity_law(spec: StepSpec, x_des: ca.SX, r: ca.SX, x_hat: ca.SX,
                  p_hat: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(x'_des, x_des+) of ``PostureLoop.advance``'s velocity law with its anti-windup."""
    g, dt = spec.posture, spec.dt_s
    lo, hi = spec.support_m
    x_lo, x_hi = lo + g.support_margin_m, hi - g.support_margin_m
    xd_des = r[1] + g.k_x_1_s * (r[0] - x_hat) - g.k_z_1_s * (r[2] - p_hat)
    x_new = x_des + dt * xd_des
    low = ca.if_else(x_hat - g.x_des_window_m > x_lo, x_hat - g.x_des_window_m, x_lo)
    high = ca.if_else(x_hat + g.x_des_window_m < x_hi, x_hat + g.x_des_window_m, x_hi)
    clamp = ca.logic_or(x_new < low, x_new > high)
    clamped = ca.fmin(ca.fmax(x_new, ca.fmin(low, high)), ca.fmax(low, high))
    return (ca.if_else(clamp, (clamped - x_des) / dt, xd_des),
            ca.if_else(clamp, clamped, x_new))


def _posture(spec: StepSpec, state: ca.SX, offset: ca.SX, r: ca.SX, x_hat: ca.SX,
             p_hat: ca.SX, seated: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(posture state+, delta, delta') of ``PostureLoop.advance``, or of ``hold`` while seated
    (delta = delta' = 0, x_des = x^, the loop restarted)."""
    n, dt = spec.robot.nq, spec.dt_s
    x_des, delta, free = state[0], state[1:1 + n], state[1 + n:1 + 2 * n]
    previous, has_previous = state[1 + 2 * n:1 + 3 * n], state[1 + 3 * n]
    theta_ref, rate_ref = r[3:3 + n], r[3 + n:3 + 2 * n]
    xd_des, x_new = _velocity_law(spec, x_des, r, x_hat, p_hat)
    if spec.offset_feedforward:
        rate_ref = ca.if_else(has_previous, rate_ref + (offset - previous) / dt, rate_ref)
    weights = np.array(STRATEGY_WEIGHTS[spec.strategy][:n], dtype=float)
    clik = _build_clik_step(spec.robot, spec.posture, 1.0 / weights, dt)
    y = clik(ca.vertcat(theta_ref, offset, rate_ref, delta, free, xd_des, x_new))
    new_delta, new_rate, new_free = y[:n], y[n:2 * n], y[2 * n:3 * n]
    moving = ca.vertcat(x_new, new_delta, new_free, offset, 1.0)
    held = ca.vertcat(x_hat, ca.SX.zeros(n), ca.SX.ones(n), ca.SX.zeros(n), 0.0)
    zeros = ca.SX.zeros(n)
    return (ca.if_else(seated, held, moving), ca.if_else(seated, zeros, new_delta),
            ca.if_else(seated, zeros, new_rate))


def _primary(spec: StepSpec, xc: ca.SX, w: ca.SX, level: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(x_c+, y = [u_m, theta_o]) of ``ControllerRunner.step`` at the inhibition level s."""
    nominal, inhibited, n = spec.nominal, spec.inhibited, spec.robot.nq
    g0 = np.block([[nominal.A, nominal.B], [nominal.C, nominal.D]])
    g: ca.SX | ca.DM
    if inhibited is None:
        w = ca.vertcat(w[:n] * (1.0 - level), w[n:])
        g = ca.DM(g0)
    else:
        g1 = np.block([[inhibited.A, inhibited.B], [inhibited.C, inhibited.D]])
        blend = ca.DM(g1 - g0) * level + ca.DM(g0)
        g = ca.if_else(level == 0.0, ca.DM(g0), ca.if_else(level == 1.0, ca.DM(g1), blend))
    result = ca.mtimes(g, ca.vertcat(xc, w))
    ns = nominal.n_states
    return result[:ns], result[ns:]


def build_step_function(spec: StepSpec) -> ca.Function:
    """``exotraj_step(x, m, r) -> (x_next, u, flags, diag)`` (module docstring)."""
    lay, robot = spec.layout, spec.robot
    n, ns = lay.n, lay.n_c
    x, m, r = (ca.SX.sym(name, size) for name, size in
               (("x", lay.n_state), ("m", lay.n_measurement), ("r", lay.n_reference)))
    theta_m, velocity_m, emg = m[:n], m[n:2 * n], m[2 * n:3 * n]
    zmp_meas, seated = m[3 * n], m[3 * n + 1]
    com = SymbolicModel(robot).com(theta_m)
    kalman, p_hat = _estimator(spec, x[lay.kalman:lay.kalman + 3], com[0], zmp_meas, com[2])
    inhibitor = x[lay.inhibitor:lay.inhibitor + 6]
    if spec.inhibitor:
        inhibitor = _inhibitor(spec, inhibitor, p_hat, 1 - seated)
    offset = x[lay.offset:lay.offset + n]
    posture = x[lay.posture:lay.offset]
    delta = rate = ca.SX.zeros(n)
    if spec.posture_control:
        posture, delta, rate = _posture(spec, posture, offset, r, kalman[0], p_hat, seated)
    level = inhibitor[5]
    w = ca.vertcat(emg, r[3:3 + n] + delta - theta_m, r[3 + n:3 + 2 * n] + rate - velocity_m)
    xc, y = _primary(spec, x[:ns], w, level)
    motor = y[:n] + r[3 + 5 * n:3 + 6 * n]  # the seat carries its planned share
    ahead = r[3 + 2 * n:3 + 5 * n]
    u = _build_motor_command(robot)(ca.vertcat(ahead, delta, motor, y[n:]))
    limit = np.asarray(robot.max_torque_nm, dtype=float)
    m_lo, m_hi, r_lo, r_hi = input_ranges(spec)
    seated_ok = ca.logic_or(seated == 0.0, seated == 1.0)
    ok = ca.logic_and(ca.logic_and(_admitted(m, m_lo, m_hi), _admitted(r, r_lo, r_hi)),
                      seated_ok)
    x_next = ca.vertcat(xc, kalman, inhibitor, posture, y[n:])
    x_next = ca.if_else(ok, x_next, x)
    u = ca.if_else(ok, u, ca.SX.zeros(n))
    saturated = ca.vertcat(*[ca.fabs(u[i]) >= limit[i] for i in range(n)])
    flags = ca.vertcat(inhibitor[2], saturated, 1 - ok)
    diag = ca.vertcat(kalman, p_hat, level, delta, y[n:])
    return ca.Function("exotraj_step", [x, m, r], [x_next, u, flags, diag],
                       ["x", "m", "r"], ["x_next", "u_nm", "flags", "diag"])


def initial_state(spec: StepSpec, com_x_m: float) -> np.ndarray:
    """The state at reset (``reset`` of the loop's parts): the laws at rest, the filter at
    rest at the COG ``com_x_m`` [m], the inhibitor off, the postural loop's x_des there."""
    lay = spec.layout
    x = np.zeros(lay.n_state)
    x[lay.kalman] = com_x_m
    x[lay.posture] = com_x_m
    x[lay.posture + 1 + lay.n:lay.posture + 1 + 2 * lay.n] = 1.0
    return x


def build_reset_function(spec: StepSpec) -> ca.Function:
    """``exotraj_reset(theta_rad) -> x0``: ``initial_state`` at the whole-body COG x of the
    posture ``theta_rad`` [rad] (the plan's first reference sample, as the loop resets)."""
    theta = ca.SX.sym("theta", spec.robot.nq)
    com_x = SymbolicModel(spec.robot).com(theta)[0]
    lay = spec.layout
    x = [ca.SX(v) for v in initial_state(spec, 0.0)]
    x[lay.kalman] = x[lay.posture] = com_x
    return ca.Function("exotraj_reset", [theta], [ca.vertcat(*x)], ["theta_rad"], ["x0"])
