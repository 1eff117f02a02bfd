"""The faults in the sagittal loop, held to their physics: a weak motor never delivers more
than its share of the limit, a late cycle applies the command of exactly 2 samples before, a
force-sensor offset moves the measured ZMP by offset x lever / weight, a heavier plant's
gravity torque is the model's times the ratio; the EMG faults zero or spike what is read."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from exotraj.model import GRAVITY_M_S2
from exotraj.simulation import SimulationSettings
from exotraj.simulation.faults import DEFAULT_SIZES, Fault, onset_of, parse_fault
from exotraj.simulation.sagittal import simulator
from exotraj.simulation.sagittal.faults import FaultyPlant, inject_fault, scaled_robot
from exotraj.simulation.sagittal.loop_parts import build_parts
from tests.simulation.conftest import problem

#: A short stretch of the keyframe sit-stand cycle: what the fault tests simulate [s].
SHORT_S = 1.0


def _short():  # type: ignore[no-untyped-def]
    full = problem("nominal")
    return dataclasses.replace(full, reference=full.reference.truncated(SHORT_S))


def _parts(fault: Fault, seed: int = 0):  # type: ignore[no-untyped-def]
    prob = _short()
    settings = SimulationSettings(seed=seed, fault=fault)
    return prob, inject_fault(prob, settings, build_parts(prob, settings, None, None))


def _run_keeping_plant(monkeypatch: pytest.MonkeyPatch, fault: Fault):  # type: ignore[no-untyped-def]
    """Simulate the short problem with ``fault``; (result, the plant the loop ran on)."""
    kept = {}

    def spy(problem, settings, parts):  # type: ignore[no-untyped-def]
        kept["parts"] = inject_fault(problem, settings, parts)
        return kept["parts"]

    monkeypatch.setattr(simulator, "inject_fault", spy)
    result = simulator.simulate(_short(), SimulationSettings(fault=fault))
    return result, kept["parts"].plant


def test_fault_defaults_and_parsing() -> None:
    assert Fault("motor_weak").size == pytest.approx(0.7)
    assert Fault("latency").size == pytest.approx(0.002)
    assert Fault("sensor_noise").size == pytest.approx(3.0)
    assert parse_fault("motor_weak:0.6") == Fault("motor_weak", 0.6)
    assert parse_fault("emg_dropout").label == f"emg_dropout:{DEFAULT_SIZES['emg_dropout']:g}"
    for bad in ("nonsense", "motor_weak:1.5", "motor_weak:x", "inertia_mismatch:-1"):
        with pytest.raises(ValueError):
            parse_fault(bad)


def test_onset_is_drawn_from_the_seed_inside_the_run() -> None:
    fault = Fault("emg_dropout")
    onsets = [onset_of(fault, 10.0, seed) for seed in range(20)]
    assert onsets == [onset_of(fault, 10.0, seed) for seed in range(20)]  # reproducible
    assert all(2.0 <= t <= 7.0 for t in onsets) and len(set(onsets)) == 20
    assert onset_of(Fault("motor_weak"), 10.0, 3) == 0.0  # there from power-on
    assert onset_of(Fault("latency", onset_s=1.25), 10.0, 3) == 1.25


def test_force_bias_shifts_the_measured_zmp_by_bias_lever_over_weight() -> None:
    prob, clean = _parts(Fault("sensor_noise", 1.0, onset_s=0.0))  # noise unchanged
    _, biased = _parts(Fault("force_bias", 40.0, onset_s=0.5))
    k0 = int(round(0.5 / prob.reference.dt_s))
    weight = prob.robot.total_mass_kg * GRAVITY_M_S2
    expected = 40.0 * prob.support_m[1] / weight  # toe sensor, 0.25 m ahead of the ankle
    shift = biased.noise_p - clean.noise_p
    np.testing.assert_allclose(shift[k0:], expected, rtol=1e-12)
    np.testing.assert_array_equal(shift[:k0], 0.0)
    assert expected == pytest.approx(0.0109, abs=2e-4)  # 40 N x 0.25 m / ~920 N


def test_sensor_noise_triples_the_encoder_and_zmp_noise() -> None:
    _, clean = _parts(Fault("sensor_noise", 1.0, onset_s=0.0))
    _, noisy = _parts(Fault("sensor_noise", onset_s=0.0))
    for a, b in ((clean.noise_q, noisy.noise_q), (clean.noise_v, noisy.noise_v),
                 (clean.noise_p, noisy.noise_p)):
        np.testing.assert_allclose(b, 3.0 * a, rtol=1e-12)


def test_emg_dropout_zeroes_every_channel_for_half_a_second() -> None:
    _, parts = _parts(Fault("emg_dropout", onset_s=0.2))
    emg = parts.patient.emg_log
    assert parts.patient.idle
    np.testing.assert_array_equal(emg[200:700], 0.0)
    assert np.all(emg[:200] != 0.0) and np.all(emg[700:] != 0.0)


def test_emg_spikes_reach_their_size() -> None:
    _, clean = _parts(Fault("sensor_noise", 1.0, onset_s=0.0))
    _, spiked = _parts(Fault("emg_spike", 40.0, onset_s=0.2))
    extra = spiked.patient.emg_log - clean.patient.emg_log
    assert np.max(np.abs(extra)) == pytest.approx(40.0, rel=1e-12)  # (no two overlap here)
    assert np.count_nonzero(np.any(extra != 0.0, axis=1)) <= 5 * 2  # five 2 ms spikes
    np.testing.assert_array_equal(extra[:200], 0.0)


def test_inertia_mismatch_scales_the_plant_gravity_torque_by_the_ratio() -> None:
    robot = _short().robot
    heavy = scaled_robot(robot, 1.3)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(robot.lower_rad, robot.upper_rad)
        g_model = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
        g_plant = pin.computeGeneralizedGravity(heavy.model, heavy.model.createData(), q)
        np.testing.assert_allclose(g_plant, 1.3 * g_model, rtol=1e-12, atol=1e-12)
    moving = robot.total_mass_kg - robot.fixed_mass_kg
    assert heavy.total_mass_kg == pytest.approx(robot.fixed_mass_kg + 1.3 * moving)
    _, parts = _parts(Fault("inertia_mismatch", -0.3))
    assert isinstance(parts.plant, FaultyPlant)
    assert parts.plant.robot.total_mass_kg == pytest.approx(robot.fixed_mass_kg + 0.7 * moving)


def test_weak_motor_never_delivers_more_than_its_share(monkeypatch: pytest.MonkeyPatch) -> None:
    result, plant = _run_keeping_plant(monkeypatch, Fault("motor_weak", 0.05))
    limit = 0.05 * np.asarray(_short().robot.max_torque_nm)
    sent, applied = np.array(plant.sent), np.array(plant.applied)
    assert np.any(np.abs(sent) > limit)  # the controller asked for more: the clip bound
    assert np.all(np.abs(applied) <= limit + 1e-12)
    # C_m relaxes towards the applied command: after five motor lags it stays under the limit
    lag = int(5 * _short().motor_time_constant_s / _short().reference.dt_s)
    assert np.all(np.abs(result.motor_torque_nm[lag:]) <= limit + 1e-9)


def test_latency_applies_the_command_of_exactly_two_samples_before(
        monkeypatch: pytest.MonkeyPatch) -> None:
    _, plant = _run_keeping_plant(monkeypatch, Fault("latency", onset_s=0.3))
    sent, applied = np.array(plant.sent), np.array(plant.applied)
    k0 = 300
    assert plant.delay_samples == 2
    np.testing.assert_array_equal(applied[:k0], sent[:k0])
    np.testing.assert_array_equal(applied[k0:], sent[k0 - 2:-2])
    assert not np.array_equal(applied[k0:], sent[k0:])  # the command does change
