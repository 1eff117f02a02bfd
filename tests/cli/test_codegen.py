"""``exotraj codegen``: the C package of sit_to_stand builds with ``cc -std=c99 -Wall -Werror
-O2`` (its own Makefile), and its harness replays the recorded log to the Python step's
commands (``expected_commands.csv``, the Python loop's parts on the same log); a frontal
exercise is invalid input (exit 2)."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

from exotraj.cli import main
from exotraj.control.compiled.build import c_compiler
from tests import cache

#: The harness (C, the CasADi step) against the Python step: the bound of
#: tests/control/compiled/test_step_function.py (round-off in a different order, carried by
#: the states), relative to each column's largest magnitude over the log.
PYTHON_RTOL = 1e-12


def test_codegen_sit_to_stand_builds_and_replays(tmp_path):
    out = tmp_path / "c"
    code, stdout = cache.cli_folder(["codegen", "--exercise", "sit_to_stand", "--json"], out)
    assert code == 0
    summary = json.loads(stdout)
    assert {"exotraj_step.c", "exotraj_step.h", "main.c", "Makefile", "README.md",
            "step_log.csv", "expected_commands.csv"} <= set(summary["files"])
    assert summary["design_sha256"] in (out / "exotraj_step.h").read_text()
    assert summary["plan_sha256"] in (out / "README.md").read_text()
    if c_compiler() is None or shutil.which("make") is None:
        pytest.skip("no C compiler or make on PATH: the package was written, not built")
    built = subprocess.run(["make", "-C", str(out), "exotraj_harness"], capture_output=True,
                           text=True, check=False)
    assert built.returncode == 0, built.stdout + built.stderr
    assert "-std=c99 -Wall -Werror -O2" in built.stdout
    done = subprocess.run(["./exotraj_harness", "step_log.csv", "0"], cwd=out,
                          capture_output=True, text=True, check=True)
    harness = np.array([[float(v) for v in line.split(",")]
                        for line in done.stdout.splitlines()[1:]])
    expected = np.loadtxt(out / "expected_commands.csv", delimiter=",", skiprows=1)
    assert done.stdout.splitlines()[0] == (out / "expected_commands.csv").read_text(
    ).splitlines()[0]
    assert harness.shape == expected.shape == (summary["samples"], expected.shape[1])
    scale = np.maximum(np.max(np.abs(expected), axis=0), 1e-300)
    assert np.all(np.abs(harness - expected) <= PYTHON_RTOL * scale)


def test_codegen_refuses_a_frontal_exercise(tmp_path, capsys):
    assert main(["codegen", "--exercise", "weight_shift", "--out", str(tmp_path / "c")]) == 2
    assert "sagittal step only" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_simulate_compiled_refuses_a_frontal_exercise(tmp_path, capsys):
    argv = ["simulate", "--exercise", "weight_shift", "--compiled", "controller", "--out",
            str(tmp_path / "s")]
    assert main(argv) == 2
    assert "sagittal" in capsys.readouterr().err


@pytest.mark.acceptance
@pytest.mark.skipif(c_compiler() is None, reason="no C compiler (cc) on PATH")
@pytest.mark.parametrize("compiled", ["controller", "law"])
def test_simulate_compiled_controller_sit_to_stand(compiled, tmp_path):
    """``exotraj simulate --compiled controller`` runs the C whole step (``law``: the C law
    alone) and passes its checks."""
    code, stdout = cache.cli_folder(["simulate", "--exercise", "sit_to_stand", "--compiled",
                                     compiled, "--json"], tmp_path / "s")
    assert code == 0
    summary = json.loads(stdout.splitlines()[-1])
    assert summary["compiled"]["runs"] == compiled
    assert summary["compiled"]["faults"] == 0
    assert summary["compiled"]["library"].endswith("libexotraj_step.so")


@pytest.mark.acceptance  # about 2 min: the design and a 20 s exercise's recording
@pytest.mark.skipif(c_compiler() is None, reason="no C compiler (cc) on PATH")
def test_codegen_of_a_design_folder(tmp_path):
    """``--controller DIR``: the design of ``exotraj design`` (with its inhibited variant) is
    the package's law; its harness replays the log to that law's Python step."""
    design = tmp_path / "design"
    assert cache.cli_folder(cache.SAGITTAL_DESIGN, design)[0] == 0
    out = tmp_path / "c"
    code, stdout = cache.cli_folder(["codegen", "--exercise", "quiet_standing", "--controller",
                                     str(design), "--json"], out)
    assert code == 0
    if shutil.which("make") is None:
        pytest.skip("no make on PATH")
    assert subprocess.run(["make", "-C", str(out), "exotraj_harness"], capture_output=True,
                          check=False).returncode == 0
    done = subprocess.run(["./exotraj_harness", "step_log.csv", "0"], cwd=out,
                          capture_output=True, text=True, check=True)
    harness = np.array([[float(v) for v in line.split(",")]
                        for line in done.stdout.splitlines()[1:]])
    expected = np.loadtxt(out / "expected_commands.csv", delimiter=",", skiprows=1)
    scale = np.maximum(np.max(np.abs(expected), axis=0), 1e-300)
    assert np.all(np.abs(harness - expected) <= PYTHON_RTOL * scale)
