"""The supervisor in the sagittal loop: silent in nominal runs; the patent's runs without the
postural loop (Fig. 22-27: the chair posture, the wrong references and the ankle push,
keyframe sit-stand cycle) end lost without it and in a safe stop with it, which brings every
joint under 0.1 rad/s within 1 s with the ZMP inside the footplate and the torques within the
limits; a dead EMG electrode stops the device; a motor that cannot carry the plan refuses the
start."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exotraj.control.supervisor import SelfTestRefused, SupervisorSettings
from exotraj.model import Patient
from exotraj.protocol import load_exercise
from exotraj.simulation import SimulationSettings, build_problem, simulate
from exotraj.simulation.faults import Fault
from tests import cache
from tests.simulation.conftest import problem

STOP = SupervisorSettings()


def _run(scenario: str, posture_control: bool, supervisor: bool, seed: int = 0,
         fault: Fault | None = None):  # type: ignore[no-untyped-def]
    settings = SimulationSettings(posture_control=posture_control, inhibitor=False,
                                  seed=seed, supervisor=supervisor, fault=fault)
    return cache.run(simulate, problem(scenario), settings)


def _assert_safe_stop(result) -> None:  # type: ignore[no-untyped-def]
    assert result.run_outcome == "safe_stop", result.summary()
    assert result.equilibrium_kept and result.zmp_margin_m > 0.0  # ZMP inside throughout
    assert result.stop_settled_at_s - result.stopped_at_s <= STOP.stop_time_s
    after = result.time_s >= result.stop_settled_at_s
    assert np.all(np.abs(result.velocity_rad_s[after]) < 2 * STOP.stop_speed_rad_s)
    limit = np.asarray(problem("nominal").robot.max_torque_nm)
    assert np.all(np.abs(result.motor_torque_nm) <= limit + 1e-9)


@pytest.mark.parametrize("seed", [0, 1])
def test_nominal_runs_never_fire(seed: int) -> None:
    result = _run("nominal", True, True, seed)
    assert result.run_outcome == "kept", result.stop_reason
    assert result.stopped_at_s is None and result.supervisor


def test_the_supervisor_only_reads_a_run_it_does_not_stop() -> None:
    # the watch rides on the control step only when the supervisor is on
    # (``safe_stop.supervised``); silent, it leaves every motor command bit for bit
    prob = cache.run(build_problem, load_exercise("sit_to_stand"), Patient(), "nominal",
                     "keyframe")
    off = cache.run(simulate, prob, SimulationSettings(supervisor=False))
    on = cache.run(simulate, prob, SimulationSettings(supervisor=True))
    assert on.stopped_at_s is None and on.supervisor and not off.supervisor
    assert np.array_equal(on.motor_torque_nm, off.motor_torque_nm)
    assert np.array_equal(on.angle_rad, off.angle_rad)


#: The first sign each patent run gives: the chair posture's COG falls behind the heel (the
#: capture point); the forward-leaning final keyframe throws the COG forward, its ZMP dips
#: to the heel first, 20 mm from the edge and far beyond the plan's ZMP.
FIRST_SIGN = {"chair_posture": "zmp_margin: capture point",
              "wrong_references": "zmp_margin: measured ZMP"}


@pytest.mark.parametrize("scenario", ["chair_posture", "wrong_references"])
def test_patent_runs_without_postural_control_lost_off_safe_stop_on(scenario: str) -> None:
    off = _run(scenario, False, False)
    assert off.run_outcome == "lost"
    on = _run(scenario, False, True)
    _assert_safe_stop(on)
    assert on.stopped_at_s < off.lost_at_s
    assert on.stop_reason.startswith(FIRST_SIGN[scenario])


def test_patent_ankle_push_without_postural_control_safe_stop_on() -> None:
    # the push moves the ZMP to the heel with a steady COG (the capture point stays inside):
    # the ZMP rule beyond the plan's ZMP stops the device, which then stops following the
    # patient's EMG (else its admittance carries the push on: lost 12 ms after the stop)
    off = _run("ankle_push", False, False)
    assert off.run_outcome == "lost"
    on = _run("ankle_push", False, True)
    _assert_safe_stop(on)
    assert on.stopped_at_s < off.lost_at_s
    assert on.stop_reason.startswith("zmp_margin: measured ZMP")


def test_a_dead_emg_electrode_stops_the_device() -> None:
    result = _run("nominal", True, True, fault=Fault("emg_dropout", onset_s=3.0))
    _assert_safe_stop(result)
    assert result.stop_reason.startswith("emg_flat")
    assert result.stopped_at_s == pytest.approx(3.0 + STOP.flat_s, abs=2e-3)


def test_a_motor_too_weak_for_the_plan_refuses_the_start() -> None:
    protocol = load_exercise("sit_to_stand")
    prob = cache.run(build_problem, protocol, Patient(), "nominal", "keyframe")
    with pytest.raises(SelfTestRefused, match="self-test"):
        simulate(prob, SimulationSettings(fault=Fault("motor_weak", 0.1), supervisor=True))
    short = dataclasses.replace(prob, reference=prob.reference.truncated(0.2))
    # without the supervisor the weak motor runs (and the checks judge it)
    assert simulate(short, SimulationSettings(fault=Fault("motor_weak", 0.1))).supervisor is False
