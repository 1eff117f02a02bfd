"""The inhibited design of [0117] beside the nominal one, as the pair the primary loop blends.

``exotraj design`` writes ``controller_inhibited.npz`` / ``.json`` beside ``controller.*``: the
same patient, posture and form with a stiffer admittance (k_o x the factor in its json
``inhibited.stiffness_factor``). ``load_designed_pair`` reads both (``design.folder.read_design``,
``read_inhibited_design``) and returns them as two ``DiscreteController`` variants of ONE
parallel controller (``parallel_pair``) for ``ControllerRunner(nominal, inhibited)``: the
inhibitor's smooth level s then blends the two designs' outputs while both run on the same
inputs, so no state has to be transferred when s moves (bumpless).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from exotraj.control.sagittal.designed import adapt_design
from exotraj.control.sagittal.primary import DiscreteController
from exotraj.design.folder import (
    SAGITTAL_JOINT_NAMES,
    SAMPLE_TIME_S,
    has_inhibited_design,
    read_design,
    read_inhibited_design,
)
from exotraj.errors import DesignError

__all__ = ["load_designed_pair", "parallel_pair"]


def parallel_pair(
    nominal: DiscreteController, inhibited: DiscreteController
) -> tuple[DiscreteController, DiscreteController]:
    """The two designs running in parallel on the same inputs, as the (nominal, inhibited)
    variants ``ControllerRunner`` blends: both have the stacked state [x_nominal; x_inhibited],
    A = diag(A_0, A_1), B = [B_0; B_1]; the nominal variant outputs C_0 x_0 + D_0 w, the
    inhibited one C_1 x_1 + D_1 w. The runner's blend (1 - s) G_0 + s G_1 keeps A and B (both
    states always run, warmed by the same inputs: no bump when s moves) and gives the output
    (1 - s) y_0 + s y_1, continuous in the inhibitor's smooth level s."""
    if nominal.input_names != inhibited.input_names or (
        nominal.output_names != inhibited.output_names
    ):
        raise DesignError("the inhibited design must have the nominal one's inputs and outputs")
    if abs(nominal.dt_s - inhibited.dt_s) > 1e-15:
        raise DesignError(
            f"inhibited design sampled every {inhibited.dt_s} s, the nominal every "
            f"{nominal.dt_s} s: they must agree"
        )
    n0, n1 = nominal.n_states, inhibited.n_states
    a = np.block([[nominal.A, np.zeros((n0, n1))], [np.zeros((n1, n0)), inhibited.A]])
    b = np.vstack([nominal.B, inhibited.B])
    no = nominal.C.shape[0]
    c0 = np.hstack([nominal.C, np.zeros((no, n1))])
    c1 = np.hstack([np.zeros((no, n0)), inhibited.C])
    names = (nominal.input_names, nominal.output_names)
    return (
        DiscreteController(a, b, c0, nominal.D, nominal.dt_s, *names),
        DiscreteController(a, b, c1, inhibited.D, nominal.dt_s, *names),
    )


def load_designed_pair(
    path: Path | str,
    joint_names: tuple[str, ...] = SAGITTAL_JOINT_NAMES,
    dt_s: float = SAMPLE_TIME_S,
) -> tuple[DiscreteController, DiscreteController | None]:
    """(nominal, inhibited) of the design folder ``path`` for the simulator: the parallel pair
    (``parallel_pair``) if the folder holds an inhibited design, else (the design, None) (the
    inhibitor then ramps the EMG input)."""
    nominal = read_design(path, joint_names, dt_s)
    if not has_inhibited_design(path):
        return adapt_design(nominal), None
    stiff = read_inhibited_design(path, nominal)
    return parallel_pair(adapt_design(nominal), adapt_design(stiff))
