"""A patient's robust sagittal primary law, designed in memory: what ``exotraj design`` computes,
as the simulator's law without a design folder (``exotraj.design_controller``).

``design_primary_law`` linearizes the patient in the exoskeleton at a posture, designs and
verifies the H-infinity controller for the compliance asked (``design.sagittal.family``: the
same pipeline as ``exotraj design``), and the inhibited variant of [0117] beside it (k_o x 3,
beta_o x sqrt(3)); both are adapted to the primary loop's interface exactly as a design folder
read back is (``adapt_design``), the pair run in parallel (``parallel_pair``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from exotraj.control.sagittal.designed import DesignedController, adapt_design
from exotraj.control.sagittal.inhibited_pair import parallel_pair
from exotraj.control.sagittal.primary import DiscreteController, DiscreteLaw
from exotraj.design.sagittal.family import DesignPoint, design_inhibited, design_point
from exotraj.model import Exoskeleton, Patient, build_urdf, robot_from_xml

__all__ = ["PrimaryDesign", "design_primary_law"]


@dataclass(frozen=True, slots=True)
class PrimaryDesign:
    """A designed sagittal primary law (module docstring). ``nominal`` and ``inhibited``: the
    laws as the simulator runs them (``DiscreteController``: inputs [y_o, theta_ref - theta,
    theta'_ref - theta'], outputs [u_m, theta_o]; ``inhibited`` None without the inhibited
    design); ``design`` and ``inhibited_design``: what was designed (plant, requirements,
    verified controller, achieved DC admittance, design time)."""

    nominal: DiscreteController
    inhibited: DiscreteController | None
    design: DesignPoint
    inhibited_design: DesignPoint | None

    @property
    def problems(self) -> tuple[str, ...]:
        """What the verification found (empty: every design verifies)."""
        extra = () if self.inhibited_design is None else tuple(
            f"inhibited design: {p}" for p in self.inhibited_design.problems)
        return self.design.problems + extra

    @property
    def verified(self) -> bool:
        return not self.problems

    @property
    def hinf_norm(self) -> float:
        """The nominal design's verified H-infinity norm [-]."""
        return float(self.design.result.hinf_norm)

    def law(self) -> DiscreteLaw:
        """The pair as an ``exotraj.control.interface.Controller``."""
        return DiscreteLaw(self.nominal, self.inhibited)


def _in_memory(point: DesignPoint) -> DesignedController:
    """The design as ``read_design`` would read it back from its folder."""
    result, system = point.result, point.system
    return DesignedController(
        A_d=result.A_d, B_d=result.B_d, C_d=result.C_d, D_d=result.D_d,
        sample_time_s=result.sample_time_s, joint_names=tuple(system.plant.joint_names),
        stiffness_nm_rad=point.stiffness_nm_rad, viscosity_nms_rad=point.viscosity_nms_rad,
        gravity_stiffness_nm_rad=system.plant.gravity_stiffness, posture_rad=point.posture_rad,
        dc_admittance_rad_per_nm=point.dc_admittance_rad_per_nm, form=system.form,
        hinf_norm=float(result.hinf_norm), source="<in memory>")


def design_primary_law(
    patient: Patient,
    *,
    posture_rad: np.ndarray | None = None,
    stiffness_nm_rad: np.ndarray | float = 150.0,
    viscosity_nms_rad: np.ndarray | float = 30.0,
    exoskeleton: Exoskeleton | None = None,
    form: str = "admittance",
    order: int = 12,
    with_nlp: bool = True,
    inhibited: bool = True,
    progress: Callable[[float], None] | None = None,
) -> PrimaryDesign:
    """Design the sagittal primary law of ``patient`` in ``exoskeleton`` (default device) at
    ``posture_rad`` (ankle, knee, hip [rad]; default standing) for the compliance k_o
    ``stiffness_nm_rad`` [N m/rad], beta_o ``viscosity_nms_rad`` [N m s/rad] (one value or
    one per joint); ``with_nlp=False``: the balanced truncation only (seconds; ``exotraj
    design --no-nlp``); ``inhibited``: also the inhibited variant. ``progress``: the fraction
    done (0..1) after each design. Raises ``DesignError`` if no design can be posed; a design
    that fails its verification is returned with its ``problems``."""
    say = progress or (lambda fraction: None)
    robot = robot_from_xml(build_urdf("sagittal", patient, exoskeleton or Exoskeleton()).xml,
                           "sagittal")
    say(0.0)
    nominal = design_point(robot, patient.mass_kg, posture_rad, stiffness_nm_rad,
                           viscosity_nms_rad, form, order, with_nlp)
    say(0.5 if inhibited else 1.0)
    if not inhibited:
        return PrimaryDesign(adapt_design(_in_memory(nominal)), None, nominal, None)
    stiff = design_inhibited(robot, patient.mass_kg, nominal, with_nlp=with_nlp)
    pair = parallel_pair(adapt_design(_in_memory(nominal)), adapt_design(_in_memory(stiff)))
    say(1.0)
    return PrimaryDesign(pair[0], pair[1], nominal, stiff)
