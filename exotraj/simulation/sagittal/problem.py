"""What the sagittal closed loop simulates and how: ``SimulationProblem`` (model, references,
compliance, patient, pushes, support region), ``SimulationSettings`` (loops on/off, gains,
sensor noise, seed), and ``build_controllers``, the default primary law of a problem."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from exotraj.control import (
    AdmittanceDesign,
    DiscreteController,
    EstimatorSettings,
    InhibitorSettings,
    PostureGains,
    design_admittance_controller,
)
from exotraj.model import Robot, Seat
from exotraj.simulation.faults import Fault
from exotraj.simulation.sagittal.patient_model import BellTorque, MuscleSettings
from exotraj.simulation.sagittal.references import SimulationReference

__all__ = [
    "INHIBITED_STIFFNESS_FACTOR",
    "INHIBITED_VISCOSITY_FACTOR",
    "SimulationProblem",
    "SimulationSettings",
    "build_controllers",
]


@dataclass(frozen=True, slots=True)
class SimulationProblem:
    """What to simulate: the model, the references, the compliance the therapist set, the
    patient's intention and pushes, external torque disturbances, the support region;
    design_postures_rad: where the default primary PD is designed (averaged; [rad] each,
    ``AdmittanceDesign.design_postures_rad``; empty: the settings' own design posture);
    seat: the chair the patient sits on (the robot then has the seat frames), None: none."""

    robot: Robot
    reference: SimulationReference
    stiffness_nm_rad: np.ndarray
    viscosity_nms_rad: np.ndarray
    support_m: tuple[float, float]
    strategy: str
    motor_time_constant_s: float = 0.01
    intention: str = "follow"
    patient_pushes: tuple[BellTorque, ...] = ()
    disturbances: tuple[BellTorque, ...] = ()
    exercise: str = ""
    scenario: str = "nominal"
    design_postures_rad: tuple[tuple[float, ...], ...] = ()
    seat: Seat | None = None


@dataclass(frozen=True, slots=True)
class SimulationSettings:
    """How to simulate. Sensor noise std: angle_noise_rad [rad], velocity_noise_rad_s
    [rad/s], zmp_noise_m [m]; seed: of every noise generator; stop_on_loss: end the run when
    the ZMP leaves the support region; fault: injected into the run
    (``exotraj.simulation.faults``, None: none); supervisor: the run-time safety supervisor
    (``exotraj.control.supervisor``) watches every control cycle (on in ``exotraj simulate``,
    ``check`` and ``cohort`` unless ``--no-supervisor``)."""

    posture_control: bool = True
    inhibitor: bool = True
    posture: PostureGains = field(default_factory=PostureGains)
    estimator: EstimatorSettings = field(default_factory=EstimatorSettings)
    inhibition: InhibitorSettings = field(default_factory=InhibitorSettings)
    admittance: AdmittanceDesign = field(default_factory=AdmittanceDesign)
    muscle: MuscleSettings = field(default_factory=MuscleSettings)
    angle_noise_rad: float = 1e-4
    velocity_noise_rad_s: float = 2e-3
    zmp_noise_m: float = 3e-3
    seed: int = 0
    stop_on_loss: bool = True
    fault: Fault | None = None
    supervisor: bool = False


#: How much stiffer the admittance is while the inhibitor is on [-] ([0117]).
INHIBITED_STIFFNESS_FACTOR = 3.0
#: How much more viscous it is then [-]: by the same factor, so the admittance's time
#: constant beta_o / k_o (how fast theta_o follows the EMG) is unchanged and the inhibition
#: only scales theta_o down. It grew by the square root of the stiffness factor before (to
#: keep a virtual-inertia admittance critically damped), which made the inhibited admittance
#: sqrt(3) faster (0.058 instead of 0.1 s with the soft ankle): the inhibitor, tripped
#: near the heel edge while the patient releases an ankle push, then pulled the returning
#: ankle back faster, and the body's backward acceleration cost the heel margin (measured,
#: ankle push in quiet standing: ZMP min -48.1 mm with the square root, -42.6 mm without
#: the inhibitor, -43.1 mm with this factor).
INHIBITED_VISCOSITY_FACTOR = INHIBITED_STIFFNESS_FACTOR


def build_controllers(problem: SimulationProblem, settings: SimulationSettings
                      ) -> tuple[DiscreteController, DiscreteController]:
    """The default primary law, nominal and inhibited ([0117]: near the limits, bind the
    patient by stiffening the admittance). Inhibited, the admittance is
    ``INHIBITED_STIFFNESS_FACTOR`` stiffer and ``INHIBITED_VISCOSITY_FACTOR`` more viscous
    (the same time constant): the patient's offset theta_o shrinks to a third
    of what the same EMG would give, continuously, as the inhibitor's smooth level blends the
    two laws (``ControllerRunner.set_inhibition``, ``InhibitorSettings.ramp_s``); the postural
    loop sees the same theta_o (it corrects the commanded posture theta_ref + theta_o +
    delta), so the knee and hip give back their compensation as the ankle returns. The EMG
    cancellation -y_o stays live, so the patient's torque still does not reach the ankle
    torque (the ZMP).

    What was measured in the ankle-push scenario (postural loop on, keyframe references): a
    switch in one sample (freezing theta_o, cutting the EMG input, or the 3x stiffness) loses
    equilibrium backward 30 ms later; a 0.1 s ramp too; the 0.3 s ramp keeps it (ZMP min
    -36 mm against -38 mm without the inhibitor; at 40 N m -46 mm, where without it the run
    is lost, over four seeds). A "frozen" offset (a large viscosity, theta_o
    decaying with a 0.5-1 s time constant) fails: stopping the returning ankle accelerates
    the body forward, which moves the ZMP behind the heel. (These numbers predate the
    postural loop's offset-rate feedforward: with it the 35 N m push in the keyframe cycle
    no longer reaches the inhibitor's band, ZMP min -20 mm during the push; at 45 N m it
    trips it at 1.85 s, ZMP min -36.8 mm against -36.6 mm without the inhibitor.)"""
    k, beta = problem.stiffness_nm_rad, problem.viscosity_nms_rad
    factor = INHIBITED_STIFFNESS_FACTOR
    design = dataclasses.replace(settings.admittance,  # the device's motor lag
                                 motor_time_constant_s=problem.motor_time_constant_s)
    if (problem.design_postures_rad and not design.design_postures_rad
            and design.design_posture_rad is None):
        design = dataclasses.replace(design, design_postures_rad=problem.design_postures_rad)
    nominal = design_admittance_controller(problem.robot, k, beta, design)
    stiff = design_admittance_controller(problem.robot, np.asarray(k) * factor,
                                         np.asarray(beta) * INHIBITED_VISCOSITY_FACTOR,
                                         design)
    return nominal, stiff
