"""A solver's failure in the protocol's words: which phase, when, what, the bound, what to do.

`plan_protocol` catches the COG QP's `CogPlanInfeasible` and the joint NLP's
`JointPlanInfeasible` and re-raises them through `explain_cog_failure` /
`explain_joint_failure` as an `InfeasiblePlan` whose message names the phase (index and label),
the time, the quantity and the bound, with a suggestion; the solver's own words are its
``detail`` (for a CLI ``--verbose``; it has none yet), the problem as data its ``problems``.
`explain_torque_excess` does the same for a sampled plan whose torques leave the motors'
share of the plan (``exotraj.reference.capability``), with the torque required and available.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.errors import InfeasiblePlan
from exotraj.protocol import Protocol
from exotraj.reference.capability import (
    PLANNED_TORQUE_FRACTION,
    TORQUE_SAMPLING_SLACK,
    torque_shortfall,
    torque_suggestion,
)
from exotraj.reference.cog_qp_scoring import CogPlanInfeasible
from exotraj.reference.joint_plan import JointPlanInfeasible
from exotraj.reference.plan_result import ZMP_SAMPLING_SLACK_M, Plan
from exotraj.reference.precheck import PrecheckProblem

__all__ = ["MotorShare", "explain_cog_failure", "explain_joint_failure",
           "explain_torque_excess", "phase_at", "postcheck_plan"]

_SLOWER = "make the phase slower (a longer duration_s: the COG then needs less acceleration)"


@dataclass(frozen=True, slots=True)
class MotorShare:
    """What the motors give a plan: joint_names; max_torque_nm (n_joints,) their limits
    [N m]; fraction: the share of them a plan may use [-]; mass_kg: the patient's body mass
    [kg] (the torques are also given per kg of it)."""

    joint_names: tuple[str, ...]
    max_torque_nm: np.ndarray
    mass_kg: float
    fraction: float = PLANNED_TORQUE_FRACTION


def phase_at(protocol: Protocol, time_s: float) -> int:
    """The index of the phase running at ``time_s`` [s] (a phase owns (start, end]; t = 0 the
    first)."""
    ends = np.asarray(protocol.keyframe_times_s)[1:]
    return int(np.clip(np.searchsorted(ends, time_s - 1e-9, side="left"), 0,
                       len(protocol.phases) - 1))


def _failure(protocol: Protocol, err: InfeasiblePlan, time_s: float, quantity: str,
             value: float, bound: float, unit: str, allowed: str, what: str,
             suggestion: str) -> InfeasiblePlan:
    index = phase_at(protocol, time_s)
    problem = PrecheckProblem(protocol.source or protocol.name, index,
                              protocol.phases[index].label, time_s, quantity, value, bound,
                              unit, f"phases[{index}]", allowed, what, suggestion)
    return InfeasiblePlan(problem.message, detail=str(err), problems=(problem,))


def explain_cog_failure(err: CogPlanInfeasible, protocol: Protocol, margin_m: float,
                        zmp_ref_m: np.ndarray, lower_m: np.ndarray, upper_m: np.ndarray,
                        dt_s: float) -> InfeasiblePlan:
    """The COG QP's failure ``err`` for ``protocol``: its ZMP reference (n, 1) and support
    region (n, 2) per sample [m] (sample time ``dt_s`` [s]), shrunk by ``margin_m`` [m]."""
    axis = err.axis if 0 <= err.axis < lower_m.shape[1] else 0
    lo, hi = lower_m[:, axis] + margin_m, upper_m[:, axis] - margin_m
    ref = np.asarray(zmp_ref_m)[:, 0]
    if err.time_s is not None:
        k = int(np.clip(round(err.time_s / dt_s), 0, len(ref) - 1))
    else:  # where the reference comes closest to (or crosses) the shrunk bounds
        k = int(np.argmax(np.maximum(ref - hi, lo - ref)))
    value = err.value_m if err.value_m is not None else float(ref[k])
    bound = err.bound_m if err.bound_m is not None else float(
        hi[k] if value > 0.5 * (lo[k] + hi[k]) else lo[k])
    name = "xy"[axis]
    allowed = f"{100 * lo[k]:+.1f}..{100 * hi[k]:+.1f} cm"
    what = (f"no COG motion keeps the ZMP inside the {100 * margin_m:g} cm planning margin of "
            f"the support region (allowed {allowed} along {name}): it would reach "
            f"{100 * value:+.1f} cm")
    middle = 50 * (lo[k] + hi[k])
    suggestion = (f"{_SLOWER}, or bring the phase's ZMP target and keyframe COG toward the "
                  f"middle of the support region ({middle:+.1f} cm)")
    return _failure(protocol, err, k * dt_s, f"ZMP {name}", value, bound, "m",
                    f"{name} in {allowed}", what, suggestion)


def explain_joint_failure(err: JointPlanInfeasible, protocol: Protocol,
                          zmp_margin_m: float, motors: MotorShare | None = None
                          ) -> InfeasiblePlan:
    """The joint NLP's failure ``err`` for ``protocol`` (centre-of-pressure margin
    ``zmp_margin_m`` [m]; ``motors``: what the motors give the plan, for a torque's numbers
    in N m)."""
    if err.time_s is None:  # only equalities: no phase to name
        return InfeasiblePlan(
            f"{protocol.source or protocol.name}: no joint motion follows the keyframes and "
            f"the COG plan with every joint inside its range, motor speed and torque and the "
            f"centre of pressure {100 * zmp_margin_m:g} cm inside the stance footplate; "
            f"{_SLOWER.replace('the phase', 'the fastest phases')}", detail=str(err))
    if err.quantity.endswith(" passive torque") and motors is not None:
        joint = err.quantity.removesuffix(" passive torque")
        need = err.excess * float(motors.max_torque_nm[motors.joint_names.index(joint)])
        what = (f"no joint motion balances the body over the passive {joint} (the closest "
                f"leaves {need:.0f} N m ({need / motors.mass_kg:.2f} N m/kg) on it, which "
                "has no motor there)")
        return _failure(protocol, err, err.time_s, err.quantity, need, 0.0, "N m",
                        "|torque| <= the passive band", what,
                        torque_suggestion(joint, static=False))
    if err.quantity.endswith("torque") and motors is not None:
        joint = err.quantity.removesuffix(" torque")
        limit = float(motors.max_torque_nm[motors.joint_names.index(joint)])
        required = (motors.fraction + err.excess) * limit  # the closest motion Ipopt found
        if err.excess > 0.0:
            what = ("no joint motion keeps the torques within the motors' share: the closest "
                    "needs " + torque_shortfall(joint, required, limit, motors.mass_kg,
                                                motors.fraction))
        else:  # the torque at its bound while the keyframes or the COG plan are missed
            what = (f"no joint motion meets the keyframes and the COG plan within the motors' "
                    f"share: the closest holds {joint} at {required:.0f} N m "
                    f"({required / motors.mass_kg:.2f} N m/kg), all that its motors give the "
                    f"plan ({100 * motors.fraction:.0f} % of {limit:.0f} N m, the rest a "
                    "reserve for feedback, EMG and noise)")
        return _failure(protocol, err, err.time_s, err.quantity, required,
                        motors.fraction * limit, "N m",
                        f"|torque| <= {motors.fraction * limit:.0f} N m", what,
                        torque_suggestion(joint, static=False))
    if err.quantity.endswith("torque"):
        joint = err.quantity.removesuffix(" torque")
        what = (f"no joint motion keeps the {joint} torque within its motors (exceeded by "
                f"{100 * err.excess:.0f} % of their limit)")
        return _failure(protocol, err, err.time_s, err.quantity, err.excess, 0.0,
                        "of the motor limit", "|torque| <= the motor limit", what,
                        f"{_SLOWER}, or move {joint} less in it")
    what = (f"no joint motion keeps the {err.quantity.removeprefix('centre of pressure ')} "
            f"centre of pressure {100 * zmp_margin_m:g} cm inside the stance footplate "
            f"(exceeded by {1000 * err.excess:.1f} mm)")
    return _failure(protocol, err, err.time_s, err.quantity, err.excess, 0.0, "m",
                    f"{100 * zmp_margin_m:g} cm inside the footplate", what,
                    f"{_SLOWER}, or keep its keyframes' static COG nearer mid-foot")


def explain_torque_excess(protocol: Protocol, time_s: np.ndarray, torque_nm: np.ndarray,
                          motors: MotorShare) -> InfeasiblePlan | None:
    """The `InfeasiblePlan` of the sample of ``torque_nm`` (n, n_joints) [N m] at ``time_s``
    (n,) [s] that uses its motor the most, if it uses more than the plan's share
    (``motors.fraction`` + ``TORQUE_SAMPLING_SLACK``); else None."""
    limit = np.asarray(motors.max_torque_nm, dtype=float)
    use = np.abs(np.asarray(torque_nm)) / limit
    k, j = np.unravel_index(int(np.argmax(use)), use.shape)
    if use[k, j] <= motors.fraction + TORQUE_SAMPLING_SLACK:
        return None
    joint, required = motors.joint_names[j], float(abs(torque_nm[k, j]))
    what = "the plan needs " + torque_shortfall(joint, required, float(limit[j]),
                                                motors.mass_kg, motors.fraction)
    err = InfeasiblePlan(what)
    return _failure(protocol, err, float(time_s[k]), f"{joint} torque", required,
                    motors.fraction * float(limit[j]), "N m",
                    f"|torque| <= {motors.fraction * limit[j]:.0f} N m", what,
                    torque_suggestion(joint, static=False))


def postcheck_plan(plan: Plan, motors: MotorShare) -> None:
    """Raise InfeasiblePlan where the sampled ``plan`` leaves its support region (beyond
    ``ZMP_SAMPLING_SLACK_M``) or its motors' share (``explain_torque_excess``)."""
    protocol = plan.protocol
    where = protocol.source or protocol.name

    def phase(k: int) -> str:  # "phases[i] 'label'" of sample k
        i = phase_at(protocol, float(plan.time_s[k]))
        label = protocol.phases[i].label
        return f"phases[{i}]" + (f" '{label}'" if label else "")

    excess = np.maximum(plan.support_lower_m - plan.zmp_m, plan.zmp_m - plan.support_upper_m)
    if excess.max() > ZMP_SAMPLING_SLACK_M:
        k, axis = np.unravel_index(int(np.argmax(excess)), excess.shape)
        raise InfeasiblePlan(f"{where}: {phase(int(k))} (t = {plan.time_s[k]:.3f} s): the planned "
                             f"ZMP leaves the support region ({'xy'[axis]} = "
                             f"{plan.zmp_m[k, axis]:+.4f} m); make the phase slower")
    over = explain_torque_excess(protocol, plan.time_s, plan.torque_nm, motors)
    if over is not None:
        raise over
