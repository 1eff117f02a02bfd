"""The compiled sagittal step (one CasADi ``Function``) is the Python step: on the recorded
input log of sit_to_stand (a seated start, the seat's release, the inhibitor on for part of
the run), ``exotraj_step`` run on its own state equals ``PythonStep`` (the loop's own parts)
sample by sample, and ``PythonStep`` is the loop (the run's logged delta, theta_o and p^)."""

from __future__ import annotations

import numpy as np
import pytest

from exotraj.control.compiled.python_step import PythonStep
from exotraj.control.compiled.step_function import build_step_function, initial_state

#: |u_compiled - u_python| <= this x the joint's largest |u| of the run: the two differ only
#: in the order of their sums (round-off ~1e-16 per operation), carried along by the states
#: (the log's 5000 samples) and amplified by the law's gains and by the postural loop's
#: delta' = (delta+ - delta) / dt (x 1e3): measured 3.5e-13 on sit_to_stand.
COMMAND_RTOL = 1e-12
#: The same bound for the diagnostics (x^, p^, s, delta, theta_o), relative to each one's
#: largest magnitude of the run.
DIAG_RTOL = 1e-12


def _run_both(recorded):
    spec, log = recorded.spec, recorded.log
    function = build_step_function(spec)
    python = PythonStep(spec)
    python.reset(recorded.com_x_m)
    x = initial_state(spec, recorded.com_x_m)
    out = {key: [] for key in ("u", "u_c", "flags", "flags_c", "diag", "diag_c")}
    for k in range(log.n_samples):
        u, flags, diag = python.step(log.m[k], log.r[k])
        x_next, u_c, flags_c, diag_c = function(x, log.m[k], log.r[k])
        x = np.array(x_next).ravel()
        for key, value in (("u", u), ("u_c", u_c), ("flags", flags), ("flags_c", flags_c),
                           ("diag", diag), ("diag_c", diag_c)):
            out[key].append(np.array(value, dtype=float).ravel())
    return {key: np.array(value) for key, value in out.items()}


def test_compiled_step_equals_python_step(sit_to_stand):
    """Same events (inhibitor on, saturation, no fault) at every sample; commands and
    diagnostics within the round-off bounds above."""
    assert sit_to_stand.inhibitor_samples > 0 and sit_to_stand.seated_samples > 0
    runs = _run_both(sit_to_stand)
    np.testing.assert_array_equal(runs["flags_c"], runs["flags"])
    assert np.any(runs["flags"][:, 0] == 1.0)
    scale = np.max(np.abs(runs["u"]), axis=0)
    assert np.all(np.abs(runs["u_c"] - runs["u"]) <= COMMAND_RTOL * scale)
    diag_scale = np.max(np.abs(runs["diag"]), axis=0)
    assert np.all(np.abs(runs["diag_c"] - runs["diag"]) <= DIAG_RTOL * diag_scale + 1e-300)
    assert np.all(runs["flags_c"][:, -1] == 0.0)


@pytest.mark.acceptance
@pytest.mark.parametrize("exercise", ["limits_of_equilibrium", "quiet_standing",
                                      "sit_stand_cycle", "stand_to_sit"])
def test_compiled_step_equals_python_step_every_sagittal_exercise(exercise, record_exercise):
    """The same on the other shipped sagittal exercises' logs (sit_to_stand above)."""
    runs = _run_both(record_exercise(exercise))
    np.testing.assert_array_equal(runs["flags_c"], runs["flags"])
    scale = np.max(np.abs(runs["u"]), axis=0)
    assert np.all(np.abs(runs["u_c"] - runs["u"]) <= COMMAND_RTOL * scale)


def test_python_step_is_the_loop(sit_to_stand):
    """``PythonStep`` on the log gives the run's own p^, delta and theta_o exactly (the same
    parts in the same order on the same numbers)."""
    from exotraj.simulation.sagittal.scenarios import problem_from_plan
    from exotraj.simulation.sagittal.simulator import simulate
    from tests import cache

    result = cache.run(simulate, problem_from_plan(cache.plan("sit_to_stand")))
    python, log, n = PythonStep(sit_to_stand.spec), sit_to_stand.log, 3
    python.reset(sit_to_stand.com_x_m)
    diag = np.array([python.step(log.m[k], log.r[k])[2] for k in range(log.n_samples)])
    np.testing.assert_array_equal(diag[:, 3], result.zmp_est_x_m[:, 0])
    np.testing.assert_array_equal(diag[:, 5:5 + n], result.delta_rad)
    np.testing.assert_array_equal(diag[:-1, 5 + n:], result.offset_rad[1:])


def test_fault_on_bad_input(sit_to_stand):
    """A NaN or out-of-range measurement answers u = 0, the state held and the fault flag."""
    spec, log = sit_to_stand.spec, sit_to_stand.log
    function = build_step_function(spec)
    x = initial_state(spec, sit_to_stand.com_x_m)
    for bad in (np.nan, np.inf, 1e3):
        m = np.array(log.m[0])
        m[0] = bad
        x_next, u, flags, _ = function(x, m, log.r[0])
        assert np.all(np.array(u) == 0.0) and float(flags[-1]) == 1.0
        np.testing.assert_array_equal(np.array(x_next).ravel(), x)
    r = np.array(log.r[0])
    r[5] = np.nan
    _, u, flags, _ = function(x, log.m[0], r)
    assert np.all(np.array(u) == 0.0) and float(flags[-1]) == 1.0
