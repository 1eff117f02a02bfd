"""Simulate a plan, either plane: ``simulate(plan, controller, scenario, seed)`` -> ``Simulation``.

The plan is not made again: the sagittal loop follows the plan's references (the scenarios
that program erroneous keyframes, which the planner refuses, follow the keyframe references of
the plan's protocol as the scenario programs it: ``problem_from_plan``), the frontal loop runs
the scenario on the plan (``simulate_plan``, the default passive stance ankle).

``controller``: None (the plane's default law), exotraj's own laws (sagittal: a
``PrimaryDesign`` from ``exotraj.design_controller``, a ``DiscreteController``, a
``ScheduledController``; frontal: a ``DesignedFrontal`` or a ``FrontalDesign``), or, in
either plane, any ``exotraj.control.interface.Controller`` (frontal: run inside
``exotraj.control.frontal.external.ExternalFrontalLaw``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from exotraj.control import DiscreteController
from exotraj.control.frontal.designed import FrontalDesign
from exotraj.control.interface import Controller
from exotraj.control.sagittal.primary_design import PrimaryDesign
from exotraj.control.sagittal.scheduled import ScheduledController
from exotraj.errors import ExotrajError, SimulationInputError
from exotraj.model import Exoskeleton, build_urdf
from exotraj.reference.plan_result import Plan
from exotraj.simulation.faults import Fault
from exotraj.simulation.frontal.designed import DesignedFrontal
from exotraj.simulation.frontal.scenarios import simulate_plan
from exotraj.simulation.frontal.simulator import FrontalResult
from exotraj.simulation.sagittal.result import SimulationResult
from exotraj.simulation.sagittal.scenarios import problem_from_plan
from exotraj.simulation.sagittal.simulator import SimulationSettings
from exotraj.simulation.sagittal.simulator import simulate as simulate_sagittal

__all__ = ["Simulation", "simulate"]


@dataclass(frozen=True, slots=True)
class Simulation:
    """One closed-loop run of a plan. plane: "sagittal" or "frontal"; plan: what was
    simulated; scenario; seed: of the noise; exoskeleton: the device; result: the plane's
    own record (``SimulationResult`` sagittal, ``FrontalResult`` frontal: every trajectory);
    time_s: the samples [s] (up to the loss of equilibrium); equilibrium_kept; lost_at_s [s]
    (None: kept); zmp_margin_m: the smallest distance of the ZMP to an edge of its support
    region over the run [m] (< 0: outside; frontal: the stance foot's centre of pressure in
    single stance, the whole reaction's ZMP in double); wall_time_s [s]."""

    plane: str
    plan: Plan
    scenario: str
    seed: int
    exoskeleton: Exoskeleton
    result: SimulationResult | FrontalResult
    time_s: np.ndarray
    equilibrium_kept: bool
    lost_at_s: float | None
    zmp_margin_m: float
    wall_time_s: float


def _model_name(plan: Plan) -> str:
    return "sagittal" if plan.protocol.plane == "sagittal" else (
        f"frontal_{plan.protocol.stance or 'right'}")


def _check_device(plan: Plan, exoskeleton: Exoskeleton) -> None:
    """The plan must have been made for this patient in this device (its URDF, with the
    plan's chair where it has one: ``build_plan_robot``)."""
    from exotraj.reference.layout import build_plan_robot

    if plan.seat is not None:
        urdf = build_plan_robot(plan.protocol, plan.patient, exoskeleton)[1]
    else:
        urdf = build_urdf(_model_name(plan), plan.patient, exoskeleton)
    if urdf.xml != plan.urdf_xml:
        raise SimulationInputError(
            f"plan of {plan.protocol.name}: it was made for another exoskeleton than the one "
            "given (pass the plan's own as exoskeleton=)")


def _frontal_margin_m(result: FrontalResult) -> float:
    single = result.single_stance
    zmp = np.where(single, result.stance_zmp_m[:, 1], result.zmp_m[:, 1])
    lo, hi = result.support_y_m[:, 0], result.support_y_m[:, 1]
    return float(min(np.min(zmp - lo), np.min(hi - zmp)))


def _sagittal(plan: Plan, controller: Any, scenario: str, seed: int, exo: Exoskeleton,
              progress: Callable[[float], None] | None, fault: Fault | None = None,
              supervisor: bool = False) -> SimulationResult:
    inhibited = None
    if isinstance(controller, PrimaryDesign):
        controller, inhibited = controller.nominal, controller.inhibited
    if controller is not None and not isinstance(
            controller, DiscreteController | ScheduledController | Controller):
        raise SimulationInputError(
            f"controller {type(controller).__name__} for the sagittal plane: expected None, a "
            "PrimaryDesign (exotraj.design_controller), a DiscreteController, a "
            "ScheduledController or a Controller")
    problem = problem_from_plan(plan, scenario, exoskeleton=exo)
    settings = SimulationSettings(seed=seed, fault=fault, supervisor=supervisor)
    return simulate_sagittal(problem, settings, controller=controller,
                             inhibited_controller=inhibited, progress=progress)


def _frontal(plan: Plan, controller: Any, scenario: str, seed: int, exo: Exoskeleton,
             progress: Callable[[float], None] | None, fault: Fault | None = None,
             supervisor: bool = False) -> FrontalResult:
    if isinstance(controller, FrontalDesign):
        controller = DesignedFrontal(controller)
    if isinstance(controller, Controller) and not isinstance(controller, DesignedFrontal):
        return simulate_plan(plan, scenario, exo=exo, seed=seed, law=controller,
                             progress=progress, fault=fault)
    if controller is not None and not isinstance(controller, DesignedFrontal):
        raise SimulationInputError(
            f"controller {type(controller).__name__} for the frontal plane: expected None, "
            "a frontal design (DesignedFrontal, FrontalDesign) or a Controller (reset(), "
            "step(Measurement, Reference) -> motor torques)")
    return simulate_plan(plan, scenario, exo=exo, seed=seed, designed=controller,
                         progress=progress, fault=fault, supervisor=supervisor)


def simulate(plan: Plan, controller: Any = None, scenario: str = "nominal", seed: int = 0,
             progress: Callable[[float], None] | None = None, *,
             exoskeleton: Exoskeleton | None = None, fault: Fault | None = None,
             supervisor: bool = False) -> Simulation:
    """Simulate ``scenario`` on ``plan`` with ``controller`` (module docstring); ``seed``: the
    sensor and EMG noise; ``progress``: told the fraction done (0..1); ``exoskeleton``: the
    device the plan was made for (default: the plan's own, ``Plan.exoskeleton``); ``fault``:
    injected (``exotraj.simulation.faults``); ``supervisor``: the run-time safety supervisor
    watches (both planes; ``SelfTestRefused`` if the self-test refuses the start)."""
    own = plan.exoskeleton if isinstance(plan, Plan) else None
    exo = exoskeleton or own or Exoskeleton()
    if not isinstance(plan, Plan):
        raise SimulationInputError(f"plan: expected a Plan (exotraj.plan_protocol), got "
                                   f"{type(plan).__name__}")
    _check_device(plan, exo)
    start = time.perf_counter()
    result: SimulationResult | FrontalResult
    if plan.protocol.plane == "sagittal":
        result = _sagittal(plan, controller, scenario, seed, exo, progress, fault, supervisor)
        margin = result.zmp_margin_m
    elif plan.protocol.plane == "frontal":
        result = _frontal(plan, controller, scenario, seed, exo, progress, fault, supervisor)
        margin = _frontal_margin_m(result)
    else:  # pragma: no cover - Protocol admits these two planes only
        raise ExotrajError(f"plane {plan.protocol.plane!r}: expected sagittal or frontal")
    return Simulation(
        plane=plan.protocol.plane, plan=plan, scenario=scenario, seed=seed, exoskeleton=exo,
        result=result, time_s=result.time_s, equilibrium_kept=result.equilibrium_kept,
        lost_at_s=result.lost_at_s, zmp_margin_m=margin,
        wall_time_s=time.perf_counter() - start)
