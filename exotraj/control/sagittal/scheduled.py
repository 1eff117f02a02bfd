"""The posture-scheduled designed controller in the closed loop (``--controller DIR``).

``exotraj design --schedule-exercise NAME --out DIR`` writes one design per distinct keyframe
posture of the exercise (``DIR/posture_<i>/controller.npz`` + ``.json``, optionally the
inhibited design beside each) and ``DIR/schedule.json`` (the scheduling joint, the node
angles, the coverage it verified: ``exotraj.design.sagittal.coverage``).
``load_scheduled_controller``
reads it as a ``ScheduledController``: every design adapted as ``exotraj.control.sagittal.designed``
does, run IN PARALLEL on the same inputs (each keeps its own state, warmed by the same
signals), their outputs blended by weights of the measured angle of the scheduling joint:

    y = sum_i w_i(theta_m[j]) [(1 - s) y_i + s y_i^inhibited]

w_i are the piecewise-linear "hat" weights (``hat_weights``; the same as
``exotraj.design.sagittal.family.hat_weights``, written again on floats for the 1 kHz loop; at most
two adjacent designs share the output, each weight continuous in the angle, slope at most
1 / the smallest node gap), s the inhibitor's level (without inhibited designs the simulator
ramps the EMG input instead). Why the blend may be scheduled this way, and how much faster it
could be before it is not, is measured by ``exotraj.design.sagittal.coverage`` (frozen-time abscissa
along the exercise, Floquet exponent of the blended loop at the exercise's speed and faster).

Nothing smooths the weights: a measured angle that jumps moves the weights in one sample, and
``ScheduledRunner.max_weight_rate_per_s`` reports the fastest weight change of the run, so that
fast switching shows in the run's record instead of being hidden (tests/control/test_scheduled).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from exotraj.control.sagittal.designed import adapt_design
from exotraj.control.sagittal.primary import DiscreteController
from exotraj.design.folder import (
    SAGITTAL_JOINT_NAMES,
    SAMPLE_TIME_S,
    DesignedController,
    read_schedule,
)
from exotraj.errors import DesignError

__all__ = [
    "ScheduledController",
    "ScheduledRunner",
    "hat_weights",
    "load_scheduled_controller",
]


def hat_weights(nodes: list[float], angle: float) -> list[float]:
    """Piecewise-linear interpolation weights of ``angle`` on the increasing ``nodes`` (sum 1,
    at most two non-zero, clipped to the end nodes), on Python floats."""
    weights = [0.0] * len(nodes)
    if angle <= nodes[0]:
        weights[0] = 1.0
        return weights
    if angle >= nodes[-1]:
        weights[-1] = 1.0
        return weights
    i = 0
    while angle >= nodes[i + 1]:
        i += 1
    r = (angle - nodes[i]) / (nodes[i + 1] - nodes[i])
    weights[i], weights[i + 1] = 1.0 - r, r
    return weights


@dataclass(frozen=True, slots=True)
class ScheduledController:
    """Designs at postures, blended by the measured angle of ``joint_index`` (module
    docstring). ``controllers``: the adapted designs, ``node_rad`` their scheduling angles
    (strictly increasing) [rad]; ``inhibited``: their stiff variants, same order, or ();
    ``designs``: what was read (for the metadata); ``source``: the folder."""

    controllers: tuple[DiscreteController, ...]
    inhibited: tuple[DiscreteController, ...]
    node_rad: np.ndarray
    joint_index: int
    designs: tuple[DesignedController, ...]
    source: str

    def __post_init__(self) -> None:
        nodes = np.array(self.node_rad, dtype=float)
        nodes.setflags(write=False)
        object.__setattr__(self, "node_rad", nodes)
        if len(self.controllers) < 2 or len(nodes) != len(self.controllers):
            raise DesignError(
                f"ScheduledController: {len(self.controllers)} designs for "
                f"{len(nodes)} node angles: expected 2 or more, one angle each"
            )
        if np.any(np.diff(nodes) <= 0):
            raise DesignError(
                f"ScheduledController.node_rad = {nodes.tolist()}: expected "
                "strictly increasing angles [rad]"
            )
        if self.inhibited and len(self.inhibited) != len(self.controllers):
            raise DesignError(
                f"ScheduledController: {len(self.inhibited)} inhibited designs "
                f"for {len(self.controllers)}: expected one each or none"
            )
        first = self.controllers[0]
        for c in self.controllers + self.inhibited:
            if (c.input_names, c.output_names) != (first.input_names, first.output_names) or (
                abs(c.dt_s - first.dt_s) > 1e-15
            ):
                raise DesignError(
                    "ScheduledController: every design must have the same "
                    "inputs, outputs and sample time"
                )

    @property
    def dt_s(self) -> float:
        return self.controllers[0].dt_s

    @property
    def input_names(self) -> tuple[str, ...]:
        return self.controllers[0].input_names

    @property
    def output_names(self) -> tuple[str, ...]:
        return self.controllers[0].output_names

    def make_runner(self) -> ScheduledRunner:
        return ScheduledRunner(self)


class ScheduledRunner:
    """``ControllerRunner``'s interface (``inputs``, ``outputs``, ``step``, ``reset``,
    ``set_inhibition``, ``inhibition``) for a ``ScheduledController``, plus
    ``schedule(theta_measured)`` once per sample before ``step``.

    One matrix product per step: [x+; Y] = G [x; w] with x every design's state stacked and Y
    every design's output stacked; then y = c^T Y with the weights c = [w (1 - s), w s]."""

    def __init__(self, controller: ScheduledController) -> None:
        parts = controller.controllers + controller.inhibited
        self._n_designs = len(controller.controllers)
        self._has_inhibited = bool(controller.inhibited)
        ns = sum(c.n_states for c in parts)
        ni, no = len(controller.input_names), len(controller.output_names)
        g = np.zeros((ns + len(parts) * no, ns + ni))
        offset = 0
        for i, c in enumerate(parts):
            rows, cols = slice(offset, offset + c.n_states), slice(offset, offset + c.n_states)
            g[rows, cols] = c.A
            g[rows, ns:] = c.B
            out = slice(ns + i * no, ns + (i + 1) * no)
            g[out, cols] = c.C
            g[out, ns:] = c.D
            offset += c.n_states
        self._g = g
        self._ns, self._no, self._n_parts = ns, no, len(parts)
        self._xw = np.zeros(ns + ni)
        self._result = np.zeros(g.shape[0])
        self._stacked = self._result[ns:].reshape(len(parts), no)
        self._state, self._next_state = self._xw[:ns], self._result[:ns]
        self.inputs = self._xw[ns:]
        self.outputs = np.zeros(no)
        self._nodes = [float(v) for v in controller.node_rad]
        self._joint = controller.joint_index
        self._dt = controller.dt_s
        self._weights_list = [1.0] + [0.0] * (self._n_designs - 1)
        self._weights = np.array(self._weights_list)
        self._c = np.zeros(len(parts))
        self.inhibition = 0.0
        self.max_weight_rate_per_s = 0.0
        self._scheduled = False
        self._update_c()

    @property
    def has_inhibited(self) -> bool:
        return self._has_inhibited

    @property
    def weights(self) -> np.ndarray:
        """The designs' current blend weights (a copy)."""
        return self._weights.copy()

    @property
    def state(self) -> np.ndarray:
        return self._xw[: self._ns]

    def reset(self) -> None:
        self._xw[:] = 0.0
        self.inhibition = 0.0
        self.max_weight_rate_per_s = 0.0
        self._scheduled = False
        self._update_c()

    def _update_c(self) -> None:
        n, s = self._n_designs, self.inhibition
        if self._has_inhibited:
            self._c[:n] = self._weights * (1.0 - s)
            self._c[n:] = self._weights * s
        else:
            self._c[:] = self._weights

    def set_inhibition(self, level: float) -> None:
        """The inhibition level s in 0..1 (clipped): blends each design with its stiff variant
        (no effect without inhibited designs)."""
        level = min(max(float(level), 0.0), 1.0)
        if level != self.inhibition:
            self.inhibition = level
            self._update_c()

    def schedule(self, theta_measured: np.ndarray) -> None:
        """Set the weights from the measured joint angles [rad] (module docstring)."""
        new = hat_weights(self._nodes, float(theta_measured[self._joint]))
        old = self._weights_list
        first, self._scheduled = not self._scheduled, True
        if new == old:
            return
        if not first:
            rate = max(abs(a - b) for a, b in zip(new, old, strict=True)) / self._dt
            if rate > self.max_weight_rate_per_s:
                self.max_weight_rate_per_s = rate
        self._weights_list = new
        self._weights[:] = new
        self._update_c()

    def step(self) -> np.ndarray:
        np.dot(self._g, self._xw, out=self._result)
        self._state[...] = self._next_state
        np.dot(self._c, self._stacked, out=self.outputs)
        return self.outputs


def load_scheduled_controller(
    path: Path | str,
    joint_names: tuple[str, ...] = SAGITTAL_JOINT_NAMES,
    dt_s: float = SAMPLE_TIME_S,
) -> ScheduledController:
    """The posture schedule in the folder ``path`` (``design.folder.read_schedule``: the
    schedule file and one design folder per node), validated for a model with ``joint_names``
    at ``dt_s`` [s], every design adapted (``adapt_design``)."""
    schedule = read_schedule(path, joint_names, dt_s)
    return ScheduledController(
        tuple(adapt_design(d) for d in schedule.designs),
        tuple(adapt_design(d) for d in schedule.inhibited),
        schedule.node_rad,
        schedule.joint_index,
        schedule.designs,
        schedule.source,
    )
