"""``compiled_law``: a problem's primary law (the default admittance pair, or a designed one)
compiled to C and loaded as a ``Controller`` (``exotraj.control.compiled.law.CompiledLaw``),
for ``simulate(problem, settings, controller=law)``; ``python_law``: the same law in Python
through the same seam (``DiscreteLaw``), the run it is verified against."""

from __future__ import annotations

from pathlib import Path

from exotraj.control.compiled.law import CompiledLaw
from exotraj.control.sagittal.primary import DiscreteController, DiscreteLaw
from exotraj.errors import SimulationInputError
from exotraj.simulation.sagittal.problem import SimulationProblem, SimulationSettings
from exotraj.simulation.sagittal.step_log import reference_hash, step_spec

__all__ = ["compiled_law", "python_law"]


def _pair(problem: SimulationProblem, settings: SimulationSettings,
          controller: object, inhibited: DiscreteController | None
          ) -> tuple[DiscreteController | None, DiscreteController | None]:
    if controller is not None and not isinstance(controller, DiscreteController):
        raise SimulationInputError(
            f"--compiled controller: a {type(controller).__name__} cannot be compiled yet "
            "(a design folder's controller, or the default law)")
    return controller, inhibited


def compiled_law(problem: SimulationProblem, settings: SimulationSettings,
                 controller: object = None, inhibited: DiscreteController | None = None,
                 cache_dir: Path | None = None) -> CompiledLaw:
    """The primary law of ``problem`` (``controller``/``inhibited``; None: the default pair)
    as a compiled ``Controller`` (built with the system C compiler, cached by hash)."""
    nominal, stiff = _pair(problem, settings, controller, inhibited)
    spec = step_spec(problem, settings, nominal, stiff, plan_hash=reference_hash(problem))
    return CompiledLaw(spec, cache_dir)


def python_law(problem: SimulationProblem, settings: SimulationSettings,
               controller: object = None,
               inhibited: DiscreteController | None = None) -> DiscreteLaw:
    """The same law in Python, through the same seam."""
    nominal, stiff = _pair(problem, settings, controller, inhibited)
    spec = step_spec(problem, settings, nominal, stiff)
    return DiscreteLaw(spec.nominal, spec.inhibited)
