"""``CheckResult``: the outcome of one check, frozen."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

__all__ = ["CheckResult", "RunArrays"]


@dataclass(frozen=True, slots=True)
class CheckResult:
    """name: what was checked; passed; value: the checked quantity (the worst case over the
    run) and limit: what it is compared with, in the check's unit (named in ``detail``);
    detail: one human-readable line (where and by how much)."""

    name: str
    passed: bool
    value: float
    limit: float
    detail: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "passed", bool(self.passed))
        object.__setattr__(self, "value", float(self.value))
        object.__setattr__(self, "limit", float(self.limit))
        if not self.name or math.isnan(self.value):
            raise ValueError(f"CheckResult({self.name!r}): a name and a value are required")


class RunArrays(Protocol):
    """What the joint and torque checks read of a run (sagittal ``SimulationResult`` and
    frontal ``FrontalResult`` alike): (n_samples, n_joints) arrays and the sample times."""

    @property
    def joint_names(self) -> tuple[str, ...]: ...

    @property
    def time_s(self) -> np.ndarray: ...

    @property
    def angle_rad(self) -> np.ndarray: ...

    @property
    def motor_torque_nm(self) -> np.ndarray: ...
