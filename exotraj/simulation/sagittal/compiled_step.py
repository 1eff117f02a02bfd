"""The compiled whole control step in the sagittal closed loop: ``CompiledControlStep`` (a
``WholeStep`` for ``simulate(..., step=...)``) runs ``exotraj_step`` of the generated C
(``exotraj.control.compiled``: the Kalman estimator, the inhibitor, the postural loop, the
primary law with its inhibited variant, the feedforward and the saturation, built with the
system C compiler and cached by hash, loaded with ``ctypes``) in place of the loop's Python
parts (``exotraj.simulation.sagittal.control_step``); ``compiled_control_step`` builds it for
a problem's law.

Per sample the step is given the measurement m (the encoders' angles and rates with their
noise, the EMG y_o, the force sensors' ZMP, seated: ``exotraj.control.compiled.layout``, the
recorded log's layout) and the reference sample r from the loop's row (which the safe stop
rewrites) and the planned seat torque; it writes the command u into the feedforward's output
buffer, which the plant step reads. A fault (a non-finite or out-of-range input) answers
u = 0 with the state held (the C step's contract); its times are kept in ``faults``. The COG
of the measured angles that the loop returns (for the supervisor) is Pinocchio's, as in the
Python step: the supervisor is not part of the compiled step.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pinocchio as pin

from exotraj.control.compiled.build import CompiledStep, build_library
from exotraj.control.compiled.spec import StepSpec
from exotraj.control.compiled.step_function import initial_state
from exotraj.control.sagittal.primary import DiscreteController
from exotraj.errors import SimulationInputError
from exotraj.simulation.sagittal.control_step import ControlStep
from exotraj.simulation.sagittal.loop_parts import LoopParts, row_columns
from exotraj.simulation.sagittal.problem import SimulationProblem, SimulationSettings
from exotraj.simulation.sagittal.step_log import reference_hash, step_spec

__all__ = ["CompiledControlStep", "compiled_control_step"]


class CompiledControlStep:
    """The C library of ``spec`` (built on construction, cached by hash under ``cache_dir``,
    ``exotraj.control.compiled.build``) as a ``WholeStep``. ``library``: its path;
    ``faults``: the times [s] of the last run's samples answered by a fault."""

    def __init__(self, spec: StepSpec, cache_dir: Path | None = None) -> None:
        self.spec = spec
        self.library = build_library(spec, cache_dir)
        self.faults: list[float] = []

    def _refuse_other(self, problem: SimulationProblem, settings: SimulationSettings) -> None:
        spec = self.spec
        if (spec.posture_control, spec.inhibitor) != (settings.posture_control,
                                                      settings.inhibitor):
            raise SimulationInputError(
                "the compiled step was built with posture_control="
                f"{spec.posture_control}, inhibitor={spec.inhibitor}; the run has "
                f"{settings.posture_control}, {settings.inhibitor}: build it for the run")
        if abs(spec.dt_s - problem.reference.dt_s) > 1e-12 or spec.robot.nq != problem.robot.nq:
            raise SimulationInputError(
                f"the compiled step runs every {spec.dt_s} s on {spec.robot.nq} joints; the "
                f"run's references every {problem.reference.dt_s} s on {problem.robot.nq}")

    def bind(self, problem: SimulationProblem, settings: SimulationSettings,
             parts: LoopParts) -> ControlStep:
        """The run's ``ControlStep`` (module docstring), reset as the loop's parts are: the
        laws at rest, the filter and the postural loop at the first reference posture's COG."""
        self._refuse_other(problem, settings)
        spec, robot, ref = self.spec, problem.robot, problem.reference
        n = robot.nq
        i_q, _, i_meas, i_ff, i_emg = row_columns(n)
        compiled = CompiledStep(self.library, spec)
        compiled.x[:] = initial_state(spec, float(robot.com(np.array(ref.angle_rad[0]))[0]))
        faults, time_s = self.faults, ref.time_s
        faults.clear()
        m_view, r_view = memoryview(compiled.m), memoryview(compiled.r)  # type: ignore[arg-type]
        write_m = struct.Struct(f"{compiled.m.size}d").pack_into
        write_r = struct.Struct(f"{compiled.r.size}d").pack_into
        u, flags, diag = compiled.u, compiled.flags, compiled.diag
        command = parts.feedforward.output
        # read live: a safe stop freezes the seat's share from its sample on
        seat = np.zeros((ref.n_samples, n)) if parts.seat_torque is None else parts.seat_torque
        noise_v, step, copy = parts.noise_v, compiled.step, np.copyto
        model, data, center_of_mass = robot.model, robot.model.createData(), pin.centerOfMass
        use_inhibitor = settings.inhibitor
        offset = [0.0] * n

        def control(k, row, emg, q, v, theta_m, zmp_m, seated):
            nonlocal offset
            write_m(m_view, 0, *theta_m.tolist(), *(v + noise_v[k]).tolist(), *emg, zmp_m,
                    1.0 if seated else 0.0)
            # r: x_r, x'_r, p_r | theta_ref, theta'_ref | one lag ahead | the seat's torque
            write_r(r_view, 0, *row[:3], *row[i_q:i_meas], *row[i_ff:i_emg], *seat[k].tolist())
            if step():
                faults.append(float(time_s[k]))
            copy(command, u)
            d = diag.tolist()
            used, offset = offset, d[5 + n:]
            on = use_inhibitor and not seated and flags.item(0) != 0.0
            com_x_m, _, com_z_m = center_of_mass(model, data, theta_m).tolist()
            return d[0], d[1], d[3], on, d[5:5 + n], used, com_x_m, com_z_m

        return control


def compiled_control_step(problem: SimulationProblem, settings: SimulationSettings,
                          controller: object = None,
                          inhibited: DiscreteController | None = None,
                          cache_dir: Path | None = None) -> CompiledControlStep:
    """The whole control step of ``problem`` run with ``settings`` and the primary law
    ``controller``/``inhibited`` (None: the default admittance pair, as ``simulate`` builds
    it), compiled: pass it to ``simulate(problem, settings, controller, inhibited,
    step=...)`` with the same law."""
    if controller is not None and not isinstance(controller, DiscreteController):
        raise SimulationInputError(
            f"--compiled controller: a {type(controller).__name__} cannot be compiled yet "
            "(a design folder's controller, or the default law)")
    spec = step_spec(problem, settings, controller, inhibited, plan_hash=reference_hash(problem))
    return CompiledControlStep(spec, cache_dir)
