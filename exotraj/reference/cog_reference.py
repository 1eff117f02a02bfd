"""The result of the COG/ZMP reference stage: a frozen, self-checking ``CogReference``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from exotraj.errors import PatientError

__all__ = ["CogReference", "broadcast_bounds"]

_TRAJECTORY_FIELDS = (
    "com_m",
    "com_vel_m_s",
    "com_acc_m_s2",
    "zmp_m",
    "zmp_ref_m",
    "jerk_m_s3",
    "zmp_lower_m",
    "zmp_upper_m",
)


@dataclass(frozen=True, slots=True)
class CogReference:
    """A planned COG trajectory and its ZMP, one column per horizontal axis.

    Every trajectory array is ``(n_samples, n_axes)``, never squeezed; row k is the value at
    ``time_s[k]``. The states and the ZMP are those of the cart-table model re-simulated from
    the planned jerk (see ``simulate_cart_table``), not a solver's internal copy.

    Attributes:
        time_s: (n_samples,) sample times [s], starting at 0.
        com_m: COG position [m].
        com_vel_m_s: COG velocity [m/s].
        com_acc_m_s2: COG acceleration [m/s^2].
        zmp_m: ZMP of the re-simulated cart-table [m].
        zmp_ref_m: the ZMP reference the plan tracks [m].
        jerk_m_s3: COG jerk [m/s^3]; row k acts on [t_k, t_k + dt).
        zmp_lower_m: lower ZMP bound the plan was made for [m] (-inf where none).
        zmp_upper_m: upper ZMP bound the plan was made for [m] (+inf where none).
        method: ``"bounded_qp"`` or ``"preview"``.
        solver_status: one status per axis (OSQP's status for the QP, ``"closed_form"`` for the
            preview controller).
        solve_time_s: wall-clock time of the planning call [s].
    """

    time_s: np.ndarray
    com_m: np.ndarray
    com_vel_m_s: np.ndarray
    com_acc_m_s2: np.ndarray
    zmp_m: np.ndarray
    zmp_ref_m: np.ndarray
    jerk_m_s3: np.ndarray
    zmp_lower_m: np.ndarray
    zmp_upper_m: np.ndarray
    method: str
    solver_status: tuple[str, ...]
    solve_time_s: float

    def __post_init__(self) -> None:
        time_s = np.array(self.time_s, dtype=float)
        if time_s.ndim != 1 or time_s.size < 2 or not np.all(np.isfinite(time_s)):
            raise PatientError("time_s", time_s.shape, "a finite 1-D array of >= 2 samples")
        if np.any(np.diff(time_s) <= 0.0):
            raise PatientError("time_s", "not increasing", "strictly increasing sample times")
        time_s.setflags(write=False)
        object.__setattr__(self, "time_s", time_s)
        shape = None
        for name in _TRAJECTORY_FIELDS:
            arr = np.array(getattr(self, name), dtype=float)
            if shape is None:
                shape = (time_s.size, arr.shape[1] if arr.ndim == 2 else -1)
            if arr.shape != shape or shape[1] < 1:
                raise PatientError(
                    name, arr.shape, f"an array of shape (n_samples, n_axes) = {shape}"
                )
            bounded = name in ("zmp_lower_m", "zmp_upper_m")
            if np.any(np.isnan(arr)) or (not bounded and not np.all(np.isfinite(arr))):
                raise PatientError(name, "non-finite values", "finite values")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if np.any(self.zmp_lower_m > self.zmp_upper_m):
            raise PatientError("zmp_lower_m", "above zmp_upper_m", "zmp_lower_m <= zmp_upper_m")
        if self.method not in ("bounded_qp", "preview"):
            raise PatientError("method", self.method, "'bounded_qp' or 'preview'")
        status = tuple(str(s) for s in self.solver_status)
        if len(status) != self.n_axes:
            raise PatientError("solver_status", status, f"one status per axis ({self.n_axes})")
        object.__setattr__(self, "solver_status", status)
        object.__setattr__(self, "solve_time_s", float(self.solve_time_s))

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time_s.size)

    @property
    def n_axes(self) -> int:
        """Number of horizontal axes (columns)."""
        return int(self.com_m.shape[1])

    @property
    def dt_s(self) -> float:
        """Sample time [s]."""
        return float(self.time_s[1] - self.time_s[0])

    def tracking_error_m(self) -> np.ndarray:
        """ZMP minus its reference [m], ``(n_samples, n_axes)``."""
        return self.zmp_m - self.zmp_ref_m

    def max_tracking_error_m(self) -> float:
        """Largest absolute ZMP tracking error over all samples and axes [m]."""
        return float(np.max(np.abs(self.tracking_error_m())))

    def bound_excess_m(self) -> np.ndarray:
        """How far the ZMP is outside its bounds [m], ``(n_samples, n_axes)``.

        Positive where a bound is crossed, negative (minus the margin to the nearer bound)
        inside the region.
        """
        return np.maximum(self.zmp_m - self.zmp_upper_m, self.zmp_lower_m - self.zmp_m)

    def max_bound_excess_m(self) -> float:
        """Largest ``bound_excess_m()``: > 0 means the ZMP leaves the region somewhere [m]."""
        return float(np.max(self.bound_excess_m()))


def broadcast_bounds(value: float | np.ndarray, name: str, shape: tuple[int, int]) -> np.ndarray:
    """A ZMP bound given as a float or an array, as a (n_samples, n_axes) array [m].

    +-inf means no bound; NaN or a shape that does not broadcast raise ``PatientError``.
    """
    try:
        arr = np.broadcast_to(np.array(value, dtype=float), shape)
    except (TypeError, ValueError) as err:
        raise PatientError(name, np.shape(value), f"a float or an array of shape {shape}") from err
    if np.any(np.isnan(arr)):
        raise PatientError(name, "NaN", "numbers (+-inf for no bound)")
    return arr
