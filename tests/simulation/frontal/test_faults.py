"""The faults around the frontal loop's parts: a late cycle hands the plant the command of
exactly 2 cycles before, weak motors saturate at their share, a dead electrode zeroes the
patient's EMG-derived intentions for 0.5 s, the faults the loop does not model are refused."""

from __future__ import annotations

import types

import numpy as np
import pytest

from exotraj.errors import SimulationInputError
from exotraj.simulation.faults import Fault
from exotraj.simulation.frontal.faults import inject_fault, plant_dynamics
from exotraj.simulation.frontal.simulator import FrontalInputs


class _Law:
    """A law whose command is its call count (so a delay shows as an offset)."""

    def __init__(self) -> None:
        self.ref = types.SimpleNamespace(duration_s=10.0)
        self.calls = 0
        self.ankle_override = None

    def command(self, t: float, q: np.ndarray, v: np.ndarray, double: bool) -> np.ndarray:
        self.calls += 1
        return np.array([float(self.calls), q[0], v[0]])


def test_latency_hands_the_command_of_two_cycles_before() -> None:
    law, _ = inject_fault(Fault("latency", onset_s=0.005), _Law(), FrontalInputs(), 0)
    q, v = np.zeros(3), np.zeros(3)
    out = [law.command(k * 1e-3, q, v, True)[0] for k in range(10)]
    assert out[:5] == [1.0, 2.0, 3.0, 4.0, 5.0]  # before the onset: as computed
    assert out[5:] == [4.0, 5.0, 6.0, 7.0, 8.0]  # from the onset: 2 cycles late


def test_sensor_noise_is_three_times_the_nominal_encoder_noise() -> None:
    law, _ = inject_fault(Fault("sensor_noise", onset_s=0.0), _Law(), FrontalInputs(), 0)
    seen = np.array([law.command(0.0, np.zeros(3), np.zeros(3), True)[1:] for _ in range(4000)])
    assert np.std(seen[:, 0]) == pytest.approx(3e-4, rel=0.05)
    assert np.std(seen[:, 1]) == pytest.approx(6e-3, rel=0.05)


@pytest.fixture(scope="module")
def dynamics():
    """The default patient's frontal dynamics, standing on the right foot."""
    from exotraj.model import Patient
    from exotraj.model.frontal.dynamics import build_frontal_dynamics

    return build_frontal_dynamics(Patient())


def test_weak_motors_saturate_at_their_share(dynamics) -> None:
    """The plant's dynamics are new ones whose command saturates at 0.7 x the limit: a motor
    at 0.7 x its limit, commanded ten times the limit, stays there (its lag's input is the
    saturated command, T tau' = sat(u) - tau = 0); the controller's dynamics are unchanged
    and saturate at the URDF limit."""
    limit = np.array(dynamics.robot.max_torque_nm, dtype=float)
    plant = plant_dynamics(Fault("motor_weak"), dynamics)
    assert plant is not dynamics
    np.testing.assert_array_equal(dynamics.tau_max, limit)  # the original: untouched
    np.testing.assert_allclose(plant.tau_max, 0.7 * limit, rtol=1e-15)
    n = dynamics.model.nv
    q, v, zero = np.zeros(n), np.zeros(n), np.zeros(n)
    weak = 0.7 * limit
    _, _, tau = plant.step(q, v, weak, 10.0 * limit, zero, True)
    np.testing.assert_allclose(tau, weak, rtol=1e-15)
    dtau = plant.derivative(q, v, zero, 10.0 * limit, zero, True)[2]
    np.testing.assert_allclose(dtau * plant.motor_time_constant_s, weak, rtol=1e-12)
    dtau = dynamics.derivative(q, v, zero, 10.0 * limit, zero, True)[2]
    np.testing.assert_allclose(dtau * dynamics.motor_time_constant_s, limit, rtol=1e-12)


@pytest.mark.parametrize("limit", [[100.0, 100.0], [100.0, 100.0, 0.0, 100.0, 100.0],
                                   [100.0, float("nan"), 100.0, 100.0, 100.0]])
def test_a_torque_limit_is_one_finite_positive_number_per_joint(dynamics, limit) -> None:
    from exotraj.errors import ModelError
    from exotraj.model.frontal.dynamics import FrontalDynamics

    with pytest.raises(ModelError, match="expected 5 finite limits > 0"):
        FrontalDynamics(dynamics.robot, 0.01, torque_limit_nm=np.array(limit))


def test_no_weak_motors_no_new_dynamics(dynamics) -> None:
    assert plant_dynamics(None, dynamics) is dynamics
    assert plant_dynamics(Fault("latency"), dynamics) is dynamics


@pytest.mark.acceptance
def test_a_motor_weak_run_leaves_the_controllers_dynamics_unchanged(monkeypatch) -> None:
    """simulate_plan with motor_weak: the loop's plant saturates at 0.7 x the limits, the
    dynamics the controller was built on keep the URDF limits (nothing patched)."""
    from exotraj.simulation.frontal import scenarios
    from tests import cache

    built, ran = [], []
    build, run = scenarios.build_frontal_dynamics, scenarios.run_frontal
    monkeypatch.setattr(scenarios, "build_frontal_dynamics",
                        lambda *a, **k: built.append(build(*a, **k)) or built[-1])
    monkeypatch.setattr(scenarios, "run_frontal",
                        lambda dyn, *a, **k: ran.append(dyn) or run(dyn, *a, **k))
    result = scenarios.simulate_plan(cache.plan("weight_shift"), "nominal",
                                     fault=Fault("motor_weak"), duration_s=0.05)
    (original,), (plant,) = built, ran
    limit = np.array(original.robot.max_torque_nm, dtype=float)
    assert plant is not original and plant.robot is original.robot
    np.testing.assert_array_equal(original.tau_max, limit)
    np.testing.assert_allclose(plant.tau_max, 0.7 * limit, rtol=1e-15)
    assert np.all(np.abs(result.motor_torque_nm) <= 0.7 * limit)


def test_a_dead_electrode_zeroes_the_intentions_for_half_a_second() -> None:
    inputs = FrontalInputs(patient_ankle_nm=lambda t: 1.0,
                           patient_foot_force_n=lambda t: np.array([2.0, 3.0]))
    _, faulty = inject_fault(Fault("emg_dropout", onset_s=2.0), _Law(), inputs, 0)
    assert [faulty.patient_ankle_nm(t) for t in (1.999, 2.0, 2.499, 2.5)] == [1.0, 0, 0, 1.0]
    np.testing.assert_array_equal(faulty.patient_foot_force_n(2.2), [0.0, 0.0])
    np.testing.assert_array_equal(faulty.patient_foot_force_n(2.6), [2.0, 3.0])


@pytest.mark.parametrize("name", ["force_bias"])
def test_faults_the_frontal_loop_does_not_model_are_refused(name: str) -> None:
    with pytest.raises(SimulationInputError, match="not modelled in the frontal loop"):
        inject_fault(Fault(name), _Law(), FrontalInputs(), 0)


def test_a_command_fault_wraps_the_law_it_does_not_patch_it() -> None:
    """The sensor noise is a law object of its own around the run's law: the law's
    ``command`` untouched, what the loop sets lands on the law, and what the wrapped law
    reads is the law's input plus the draws of the fault's own stream (seed, 104729),
    bitwise, as the in-place patch drew them."""
    from exotraj.simulation.frontal.faults import FaultyFrontalLaw

    inner = _Law()
    law, _ = inject_fault(Fault("sensor_noise", onset_s=0.0), inner, FrontalInputs(), 3)
    assert isinstance(law, FaultyFrontalLaw) and law.law is inner
    assert "command" not in vars(inner)  # the method of the class, not a patched one
    law.ankle_override = (1.0, 2.0)
    assert inner.ankle_override == (1.0, 2.0) and law.ref is inner.ref
    rng = np.random.default_rng([3, 104729])
    q, v = np.linspace(0.1, 0.5, 5), np.linspace(-1.0, 1.0, 5)
    for _ in range(3):
        got = law.command(0.1, q, v, True)
        np.testing.assert_array_equal(got[1:], [q[0] + rng.normal(0.0, 3e-4, 5)[0],
                                                v[0] + rng.normal(0.0, 6e-3, 5)[0]])


def test_a_heavier_patient_is_a_heavier_plant_the_controller_keeps_its_model(dynamics) -> None:
    """inertia_mismatch +0.3: the plant's moving segments 1.3 x heavier (the robot's total
    mass: fixed + 1.3 x moving), same limits and anchor; the controller's dynamics untouched."""
    robot = dynamics.robot
    plant = plant_dynamics(Fault("inertia_mismatch"), dynamics)
    moving = robot.total_mass_kg - robot.fixed_mass_kg
    assert plant.robot.total_mass_kg == pytest.approx(robot.fixed_mass_kg + 1.3 * moving)
    assert dynamics.robot is robot and plant.robot is not robot
    np.testing.assert_array_equal(plant.tau_max, dynamics.tau_max)
    np.testing.assert_array_equal(plant.anchor_m, dynamics.anchor_m)
    law, inputs = inject_fault(Fault("inertia_mismatch"), _Law(), FrontalInputs(), 0)
    assert isinstance(law, _Law)  # the law as it was: it keeps its model


def test_the_self_test_refuses_a_weak_motor_and_a_heavier_patient(dynamics) -> None:
    """The frontal self-test (the supervisor's rule): a plan asking 100 N m of a motor that
    delivers 0.7 x 100 N m, or a plant 29 % heavier than the model, refuses the start."""
    import types

    from exotraj.control.supervisor import SelfTestRefused
    from exotraj.simulation.frontal.self_test import self_test_frontal

    n = dynamics.model.nv
    plan = types.SimpleNamespace(protocol=types.SimpleNamespace(rate_hz=100.0),
                                 torque_nm=np.full((50, n), 0.5) * np.asarray(dynamics.tau_max))
    self_test_frontal(plan, dynamics, dynamics)  # the nominal device: no refusal
    with pytest.raises(SelfTestRefused, match="cannot carry the plan"):
        self_test_frontal(plan, dynamics, dynamics.with_torque_limit(0.4 * dynamics.tau_max))
    with pytest.raises(SelfTestRefused, match="enter the patient's real mass"):
        self_test_frontal(plan, dynamics, plant_dynamics(Fault("inertia_mismatch"), dynamics))


def test_the_stop_reference_brakes_under_the_stop_speed_within_a_second() -> None:
    """The frontal stop reference (critically damped, T = 0.2 s): from 1.5 rad/s the speed
    is (1 + t/T) exp(-t/T) x 1.5 (under 0.1 rad/s at 1 s: 6 x e^-5 x 1.5 = 0.061), the angle
    ends 2 T x 1.5 = 0.6 rad further, and what is not a joint profile is held at the stop."""
    from exotraj.simulation.frontal.safe_stop import StopReference

    class _Ref:
        def sample(self, name: str, t: float) -> np.ndarray:
            return np.array([1.5 if name == "v" else t])

        def is_double(self, t: float) -> bool:
            return t < 2.0

    stop = StopReference(_Ref(), 1.0, 0.2)
    assert stop.sample("v", 2.0)[0] == pytest.approx(1.5 * 6.0 * np.exp(-5.0), rel=1e-12)
    assert stop.sample("v", 2.0)[0] < 0.1
    assert stop.sample("q", 100.0)[0] == pytest.approx(1.0 + 0.6, rel=1e-12)
    assert stop.sample("tau", 5.0)[0] == 1.0 and stop.sample("v", 0.5)[0] == 1.5
    assert stop.is_double(3.0)  # the contact mode of the stop, not the plan's lift-off
