"""The faults around the frontal loop's parts: a late cycle hands the plant the command of
exactly 2 cycles before, weak motors saturate at their share, a dead electrode zeroes the
patient's EMG-derived intentions for 0.5 s, the faults the loop does not model are refused."""

from __future__ import annotations

import types

import numpy as np
import pytest

from exotraj.errors import SimulationInputError
from exotraj.simulation.faults import Fault
from exotraj.simulation.frontal.faults import inject_fault
from exotraj.simulation.frontal.simulator import FrontalInputs


class _Law:
    """A law whose command is its call count (so a delay shows as an offset)."""

    def __init__(self) -> None:
        self.ref = types.SimpleNamespace(duration_s=10.0)
        self.calls = 0

    def command(self, t: float, q: np.ndarray, v: np.ndarray, double: bool) -> np.ndarray:
        self.calls += 1
        return np.array([float(self.calls), q[0], v[0]])


def test_latency_hands_the_command_of_two_cycles_before() -> None:
    law = _Law()
    inject_fault(Fault("latency", onset_s=0.005), law, types.SimpleNamespace(), FrontalInputs(), 0)
    q, v = np.zeros(3), np.zeros(3)
    out = [law.command(k * 1e-3, q, v, True)[0] for k in range(10)]
    assert out[:5] == [1.0, 2.0, 3.0, 4.0, 5.0]  # before the onset: as computed
    assert out[5:] == [4.0, 5.0, 6.0, 7.0, 8.0]  # from the onset: 2 cycles late


def test_sensor_noise_is_three_times_the_nominal_encoder_noise() -> None:
    law = _Law()
    inject_fault(Fault("sensor_noise", onset_s=0.0), law, types.SimpleNamespace(),
                 FrontalInputs(), 0)
    seen = np.array([law.command(0.0, np.zeros(3), np.zeros(3), True)[1:] for _ in range(4000)])
    assert np.std(seen[:, 0]) == pytest.approx(3e-4, rel=0.05)
    assert np.std(seen[:, 1]) == pytest.approx(6e-3, rel=0.05)


def test_weak_motors_saturate_at_their_share() -> None:
    dyn = types.SimpleNamespace(tau_max=np.array([100.0, 200.0, 300.0]))
    inject_fault(Fault("motor_weak"), _Law(), dyn, FrontalInputs(), 0)
    np.testing.assert_allclose(dyn.tau_max, [70.0, 140.0, 210.0])


def test_a_dead_electrode_zeroes_the_intentions_for_half_a_second() -> None:
    inputs = FrontalInputs(patient_ankle_nm=lambda t: 1.0,
                           patient_foot_force_n=lambda t: np.array([2.0, 3.0]))
    faulty = inject_fault(Fault("emg_dropout", onset_s=2.0), _Law(), types.SimpleNamespace(),
                          inputs, 0)
    assert [faulty.patient_ankle_nm(t) for t in (1.999, 2.0, 2.499, 2.5)] == [1.0, 0, 0, 1.0]
    np.testing.assert_array_equal(faulty.patient_foot_force_n(2.2), [0.0, 0.0])
    np.testing.assert_array_equal(faulty.patient_foot_force_n(2.6), [2.0, 3.0])


@pytest.mark.parametrize("name", ["force_bias", "inertia_mismatch"])
def test_faults_the_frontal_loop_does_not_model_are_refused(name: str) -> None:
    with pytest.raises(SimulationInputError, match="not modelled in the frontal loop"):
        inject_fault(Fault(name), _Law(), types.SimpleNamespace(), FrontalInputs(), 0)
