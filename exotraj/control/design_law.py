"""``exotraj.design_controller``: the robust primary law of a plan's plane, designed in memory.

One call shape for both planes, as ``exotraj.simulate`` takes them:

- a sagittal plan (or a ``Patient``, the sagittal plane): the 2-DOF H-infinity law of
  ``control.sagittal.primary_design.design_primary_law`` at the standing posture, for the
  protocol's compliance (ankle, knee, hip), with the inhibited variant of [0117] beside it;
  returns a ``PrimaryDesign``;
- a frontal plan: the Fig. 12 single-stance law of the hips (``design.frontal.complete``) at
  the balanced posture where the plan enters single stance, for the protocol's hip compliance
  (k_o, beta_o of the two hip rolls), the balance search started at the plan's posture at its
first single-stance sample; returns a ``FrontalDesign``, read back through the one
  reader of design folders (``design.folder.read_frontal_design``), so that it is exactly what
  ``exotraj design --plane frontal`` writes and ``--controller`` runs.

``with_nlp=False`` keeps the balanced truncation only (seconds instead of tens of seconds);
``progress`` is told the fraction done (0..1).
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from exotraj.control.sagittal.primary_design import PrimaryDesign, design_primary_law
from exotraj.design.folder import FrontalDesign, read_frontal_design, write_controller
from exotraj.design.frontal.complete import design_frontal_at
from exotraj.errors import DesignError
from exotraj.model import Exoskeleton, Patient
from exotraj.reference.plan_result import Plan

__all__ = ["FRONTAL_HIP_JOINTS", "design_controller"]

#: The frontal model's hip rolls (stance, free) in its joint order: the design's two channels.
FRONTAL_HIP_JOINTS = (1, 2)


def design_controller(
    subject: Plan | Patient,
    *,
    stiffness_nm_rad: np.ndarray | float | None = None,
    viscosity_nms_rad: np.ndarray | float | None = None,
    exoskeleton: Exoskeleton | None = None,
    order: int = 12,
    with_nlp: bool = True,
    progress: Callable[[float], None] | None = None,
    posture_rad: np.ndarray | None = None,
    form: str = "admittance",
    inhibited: bool = True,
) -> PrimaryDesign | FrontalDesign:
    """The primary law for ``subject`` (module docstring). ``stiffness_nm_rad`` [N m/rad],
    ``viscosity_nms_rad`` [N m s/rad]: the compliance (None: the plan's protocol's, or 150 and
    30 for a bare patient); sagittal only: ``posture_rad`` (ankle, knee, hip; default
    standing), ``form`` ("admittance" or "impedance"), ``inhibited`` (also the [0117]
    variant; the frontal inhibitor freezes the compliance itself). ``exoskeleton``: the device
    (None: a plan's own, ``Plan.exoskeleton``, else the default). Raises ``DesignError`` if
    no design can be posed."""
    if isinstance(subject, Patient):
        return design_primary_law(
            subject, stiffness_nm_rad=150.0 if stiffness_nm_rad is None else stiffness_nm_rad,
            viscosity_nms_rad=30.0 if viscosity_nms_rad is None else viscosity_nms_rad,
            exoskeleton=exoskeleton, order=order, with_nlp=with_nlp, progress=progress,
            posture_rad=posture_rad, form=form, inhibited=inhibited)
    if not isinstance(subject, Plan):
        raise DesignError(f"design_controller: expected a Plan (exotraj.plan_protocol) or a "
                          f"Patient, got {type(subject).__name__}")
    protocol = subject.protocol
    exoskeleton = exoskeleton or subject.exoskeleton
    k = np.asarray(protocol.stiffness_nm_rad if stiffness_nm_rad is None else stiffness_nm_rad,
                   dtype=float)
    b = np.asarray(protocol.viscosity_nms_rad if viscosity_nms_rad is None
                   else viscosity_nms_rad, dtype=float)
    if protocol.plane == "sagittal":
        return design_primary_law(subject.patient, stiffness_nm_rad=k, viscosity_nms_rad=b,
                                  exoskeleton=exoskeleton, order=order, with_nlp=with_nlp,
                                  progress=progress, posture_rad=posture_rad, form=form,
                                  inhibited=inhibited)
    if posture_rad is not None or form != "admittance":
        raise DesignError("design_controller: posture_rad and form are sagittal options; a "
                          "frontal design is the hips' admittance at the plan's single-stance "
                          "posture ([0077]-[0082] describe no impedance variant)")
    return _frontal(subject, _hips(k), _hips(b), order, with_nlp, progress, exoskeleton)


def _hips(value: np.ndarray) -> np.ndarray:
    """The two hip rolls' values of a per-joint frontal array (or one value for both)."""
    return value[list(FRONTAL_HIP_JOINTS)] if value.ndim == 1 and value.size > 2 else value


def _frontal(plan: Plan, k: np.ndarray, b: np.ndarray, order: int, with_nlp: bool,
             progress: Callable[[float], None] | None,
             exoskeleton: Exoskeleton | None = None) -> FrontalDesign:
    """The frontal design of ``plan``'s patient, written and read back (module docstring)."""
    say = progress or (lambda fraction: None)
    say(0.0)
    single = np.flatnonzero(~np.asarray(plan.double_stance, dtype=bool))
    if single.size == 0:
        raise DesignError(f"design_controller: the frontal plan of {plan.protocol.name} has no "
                          "single stance, where the frontal design acts")
    patient = plan.patient
    run = design_frontal_at(patient.height_m, patient.mass_kg, k, b,
                            np.asarray(plan.angle_rad)[single[0]], order=order,
                            with_nlp=with_nlp, stance=plan.protocol.stance or "right",
                            exoskeleton=exoskeleton)
    with tempfile.TemporaryDirectory(prefix="exotraj-design-") as folder:
        write_controller(Path(folder), run.system, run.result, run.summary)
        design = read_frontal_design(folder)
    say(1.0)
    return dataclasses.replace(design, source="<in memory>")
