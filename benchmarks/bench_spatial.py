"""Real-time factor of the 3-D closed loop beside its bare Pinocchio loop, same run.

    python benchmarks/bench_spatial.py [--exercise NAME] [--repeats R]

The closed loop is ``exotraj.simulation.spatial.simulate_spatial`` (the plan's planar laws on
the free-flying device: sensors, estimator, postural loop, inhibitor, primary law, held
joints, ``constraintDynamics`` RK4 plant, logging). The bare loop is the same ``SpatialPlant``
(``acceleration`` + RK4 ``step``: 4 ``constraintDynamics`` per sample) with no controller,
replaying the motor torques the closed loop applied from its start (one second: the open loop
drifts off after that, which does not change its cost). Both timed in the same process, best
of R. Real-time factor = simulated time / wall time; the issue's target is >= 5.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from exotraj.model import Exoskeleton
from exotraj.model.spatial.device import build_spatial_device
from exotraj.protocol import load_exercise
from exotraj.reference.plan import patient_for, plan_protocol
from exotraj.simulation.spatial.plant import SpatialPlant
from exotraj.simulation.spatial.result import SpatialResult
from exotraj.simulation.spatial.simulator import simulate_spatial

BARE_SAMPLES = 1000
DT_S = 1e-3


def prepare_plan(exercise: str = "weight_shift"):
    protocol = load_exercise(exercise)
    return plan_protocol(protocol, patient_for(protocol), Exoskeleton())


def bare_loop(plan, run: SpatialResult, samples: int = BARE_SAMPLES) -> float:
    """The bare plant replaying ``run``'s motor torques over ``samples``; its real-time
    factor."""
    exo = Exoskeleton()
    device = build_spatial_device(plan.patient, exo)
    n = min(samples, len(run.time_s))
    first = run.angle_rad[0]
    q = device.start_posture(first, "right" if plan.protocol.stance == "right" else "left")
    v = np.zeros(device.nv)
    stance = ("left", "right") if run.stance[0] == "double" else (run.stance[0],)
    plant = SpatialPlant(device, exo.motor_time_constant_s, DT_S, q, stance)
    motor = np.array(run.motor_torque_nm[0])
    zero = np.zeros(10)
    start = time.perf_counter()
    for k in range(n):
        a = plant.acceleration(q, v, motor)
        q, v, motor = plant.step(q, v, motor, run.motor_torque_nm[k], zero, a)
    return n * DT_S / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--exercise", default="weight_shift")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    plan = prepare_plan(args.exercise)
    closed, bare = 0.0, 0.0
    for _ in range(args.repeats):
        run = simulate_spatial(plan)
        closed = max(closed, run.real_time_factor)
        bare = max(bare, bare_loop(plan, run))
    print(f"{args.exercise}: 3-D closed loop {closed:.2f}x real time, bare Pinocchio loop "
          f"(constraintDynamics RK4) {bare:.2f}x real time")


if __name__ == "__main__":
    main()
