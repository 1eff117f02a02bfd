"""The ``exotraj simulate`` and ``exotraj check`` commands of the simulation stage (sagittal
and frontal closed loops; the frontal runs go through ``frontal_commands``).

``add_simulate_parser(subparsers)`` and ``add_check_parser(subparsers)`` add the two commands
to an ``argparse`` sub-parser set; each sets ``run=fn`` with ``fn(args) -> int``, the exit
code: 0 equilibrium kept and every check passed, 1 equilibrium lost or a check failed (the
files are still written, to look at), 2 invalid input. Invalid input raises an
``ExotrajError`` (the CLI prints it and exits 2), never an ``assert``.

This module gathers the commands' public names; each is defined with its concept:

- ``simulate_command``: ``exotraj simulate``, one exercise + scenario in closed loop; writes
  simulation.csv/.npz, metadata.json and simulation.png atomically into ``--out``
  (``out/<exercise>_<scenario>``); ``simulate_and_check``, one sagittal run and its checks.
- ``check_command``: ``exotraj check``, every shipped exercise that has the scenario (or the
  named ones), with postural control, the three checks of ``exotraj.checks`` each (frontal:
  equilibrium over the stance foot by COG and capture point, joint ranges, torques); prints
  the table, optionally JSON and JUnit XML.
- ``command_arguments``: the exit codes, ``SimulationInputError``, the options both commands
  take, and resolving ``--scenario`` / ``--exercise``.
- ``controller_options``: resolving ``--controller DIR`` (a sagittal design of ``exotraj
  design``, with its inhibited design if beside it; a posture schedule; a frontal design, for
  the frontal exercises only, with the passive stance ankle) and ``--ankle`` (the frontal
  stance ankle; invalid for the sagittal exercises). A design of the other plane than the
  exercise's, or a bad file, is invalid input (exit 2).
"""

from exotraj.simulation.check_command import add_check_parser, run_check
from exotraj.simulation.command_arguments import (
    EXIT_FAILED,
    EXIT_INVALID,
    EXIT_OK,
    SimulationInputError,
    load_exercise_for,
    resolve_scenario,
    sagittal_exercises,
)
from exotraj.simulation.simulate_command import (
    add_simulate_parser,
    run_simulate,
    simulate_and_check,
)

__all__ = [
    "EXIT_FAILED",
    "EXIT_INVALID",
    "EXIT_OK",
    "SimulationInputError",
    "add_check_parser",
    "add_simulate_parser",
    "load_exercise_for",
    "resolve_scenario",
    "run_check",
    "run_simulate",
    "sagittal_exercises",
    "simulate_and_check",
]
