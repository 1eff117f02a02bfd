"""Per-call cost of the COG Jacobian: CasADi ``f(numpy)``, CasADi through ``buffer()``, and
Pinocchio's ``jacobianCenterOfMass``, measured side by side in one run.

    python benchmarks/bench_model.py [--calls N]

Prints microseconds per call (best of 5 repeats, so background load inflates nothing but the
worst runs) and the ratios. Code that runs in loops must use the fast path
(``SymbolicModel.fast``): ``f(numpy)`` allocates CasADi DMs on every call.
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np
import pinocchio as pin

from exotraj.model import Exoskeleton, Patient, SymbolicModel, build_urdf, robot_from_xml


def _measure_model(name: str, calls: int, repeats: int) -> dict[str, float]:
    robot = robot_from_xml(build_urdf(name, Patient(), Exoskeleton()).xml, name)
    sym = SymbolicModel(robot)
    q = robot.random_configuration(np.random.default_rng(0))
    fast = sym.fast(sym.com_jacobian)
    fast.inputs[0][:] = q
    data = robot.model.createData()
    routes = {
        "casadi f(numpy)": lambda: sym.com_jacobian(q),
        "casadi buffer(), copy q in": lambda: fast(q),
        "casadi buffer(), evaluate": fast.evaluate,
        "pinocchio jacobianCenterOfMass": lambda: pin.jacobianCenterOfMass(robot.model, data, q),
    }
    out = {}
    for label, call in routes.items():
        n = max(1, calls // 10) if label == "casadi f(numpy)" else calls
        out[label] = min(timeit.repeat(call, number=n, repeat=repeats)) / n * 1e6
    return out


def measure(calls: int = 20000, repeats: int = 5) -> dict[str, dict[str, float]]:
    """Per-call time [us] of each route, per model."""
    return {name: _measure_model(name, calls, repeats) for name in ("sagittal", "frontal_right")}


def main(calls: int = 20000) -> dict[str, dict[str, float]]:
    results = measure(calls)
    print(f"{'model':<15}{'route':<34}{'us/call':>10}{'x pinocchio':>14}")
    print("(evaluate: the inputs are already in the buffer, as in a control loop that writes")
    print(" its state into FastFunction.inputs)")
    for model, routes in results.items():
        ref = routes["pinocchio jacobianCenterOfMass"]
        for label, us in routes.items():
            print(f"{model:<15}{label:<34}{us:>10.2f}{us / ref:>14.1f}")
        ratio = routes["casadi f(numpy)"] / routes["casadi buffer(), copy q in"]
        print(f"{model:<15}{'f(numpy) / buffer() copy q in':<34}{ratio:>10.1f}")
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000)
    main(parser.parse_args().calls)
