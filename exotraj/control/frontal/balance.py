"""A balanced single-stance reference: the plan re-solved for zero static stance-ankle torque.

The actuated ankle's frontal plans (``PlanSettings(passive_stance_ankle=False)``) lift the
free foot by tilting the pelvis and keep the body up with the stance ankle's motor: 20-25 N m
for the default patient, 48 N m for 1.95 m / 110 kg, whose ZMP then runs to within a few
millimetres of the footplate edge. With a passive ankle ([0074]) no such torque exists (the
default plan, ``PlanSettings()``, passive, binds it to zero dynamically and needs no
re-solve). ``balance_reference`` re-solves, at every plan sample, the three roll
joints (stance ankle, both hips; the free hip pitch and knee are kept) so that

- the free foot's sole point has the plan's y and z (the lift is unchanged), and
- the gravity torque on the stance ankle roll is zero (the COG above the ankle: [0070]),

by Newton's method on these three equations (Jacobian: the foot's y/z rows and the row of
d g_ankle / d q; ``model.frontal.plant.balance_holding_foot``, tolerance
``BALANCE_TOLERANCE``). The balanced posture is blended in over ``BALANCE_BLEND_S`` before the
planned lift-off (in double stance: the closed chain is respected because the foot stays at
its ground point) and out over the same time after the planned touchdown. Velocity and
acceleration are central differences on the plan's grid; the feedforward torque is the
single-stance inverse dynamics (RNEA) of the new reference, so its ankle entry is the small
dynamic remainder only.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from exotraj.control.frontal.controller import FrontalReference
from exotraj.model.frontal.dynamics import FrontalDynamics
from exotraj.model.frontal.plant import BALANCE_TOLERANCE, balance_holding_foot

__all__ = ["BALANCE_BLEND_S", "BALANCE_TOLERANCE", "balance_reference"]

#: The balanced posture is blended in (out) over this time before lift-off (after touchdown)
#: [s]: long against the 0.5 s pendulum time sqrt(z_c/g) ~ 0.3 s so that the COG follows it.
BALANCE_BLEND_S = 0.8


def _smoothstep(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s)


def balance_reference(
    dyn: FrontalDynamics, reference: FrontalReference, blend_s: float = BALANCE_BLEND_S
) -> FrontalReference:
    """The ``reference`` with its joint trajectory re-solved for a balanced single stance
    (module docstring); a new ``FrontalReference`` (the original is not changed)."""
    plan = reference.plan
    t = np.asarray(plan.time_s)
    q_plan = np.asarray(plan.angle_rad)
    weight = np.zeros(len(t))
    for t_lift in reference.liftoff_times_s:
        downs = reference.touchdown_times_s[reference.touchdown_times_s > t_lift]
        t_down = float(downs[0]) if downs.size else np.inf
        w_in = _smoothstep((t - (t_lift - blend_s)) / blend_s)
        w_out = 1.0 - _smoothstep((t - t_down) / blend_s)
        weight = np.maximum(weight, np.minimum(w_in, w_out))
    q = q_plan.copy()
    prev = None
    for k in np.flatnonzero(weight > 0.0):
        start = q_plan[k] if prev is None else prev
        start = start.copy()
        start[3:] = q_plan[k, 3:]
        prev = balance_holding_foot(dyn, start, np.asarray(plan.foot_m)[k, 1:3])
        q[k] = q_plan[k] + weight[k] * (prev - q_plan[k])
    dt = 1.0 / reference.rate_hz
    v = np.gradient(q, dt, axis=0)
    a = np.gradient(v, dt, axis=0)
    tau = np.array(plan.torque_nm, dtype=float)
    for k in np.flatnonzero(~reference.double):
        tau[k] = pin.rnea(dyn.model, dyn.data, q[k], v[k], a[k]) + dyn.damping * v[k]
    return FrontalReference(plan, overrides={"q": q, "v": v, "a": a, "tau": tau})
