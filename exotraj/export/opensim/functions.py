"""The functions of an OpenSim joint axis (``Constant``, ``LinearFunction``, ``SimmSpline``).

``SimmSpline`` is the cubic spline of Forsythe, Malcolm and Moler (Computer Methods for
Mathematical Computations, 1977), as OpenSim's ``SimmSpline`` builds it: the third derivative at
each end equals that of the cubic through the four end points; outside the knots the spline
goes on as the straight line of its end slope. gait2392's and Rajagopal's knee translations
are such splines of the knee angle.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from exotraj.errors import ExotrajError

__all__ = ["Function", "read_function"]

_TAGS = ("Constant", "LinearFunction", "SimmSpline")


@dataclass(frozen=True, slots=True)
class Function:
    """``kind`` "constant" (``coefficients`` = [value]), "linear" ([slope, offset]) or
    "spline" (``knots`` x and ``coefficients`` (4, n): y, b, c, d of each piece)."""

    kind: str
    coefficients: np.ndarray
    knots: np.ndarray

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if self.kind == "constant":
            return np.full_like(x, self.coefficients[0])
        if self.kind == "linear":
            return self.coefficients[0] * x + self.coefficients[1]
        y, b, c, d = self.coefficients
        k = np.clip(np.searchsorted(self.knots, x, side="right") - 1, 0, len(self.knots) - 2)
        h = x - self.knots[k]
        inner = y[k] + h * (b[k] + h * (c[k] + h * d[k]))
        lo = y[0] + (x - self.knots[0]) * b[0]
        hi = y[-1] + (x - self.knots[-1]) * b[-1]
        return np.where(x < self.knots[0], lo, np.where(x > self.knots[-1], hi, inner))

    def pieces(self) -> tuple[np.ndarray, np.ndarray]:
        """The function as cubic pieces, for evaluating many functions at once: ``knots`` (k,)
        and ``table`` (k + 1, 5) of (origin, y, b, c, d); at x, piece i = the number of knots
        <= x, value ``y + h (b + h (c + h d))`` with h = x - origin. A spline's first and last
        pieces are its end lines; a constant or linear function is one piece and no knot."""
        if self.kind == "constant":
            return np.zeros(0), np.array([[0.0, self.coefficients[0], 0.0, 0.0, 0.0]])
        if self.kind == "linear":
            slope, offset = self.coefficients
            return np.zeros(0), np.array([[0.0, offset, slope, 0.0, 0.0]])
        y, b, c, d = self.coefficients
        x = self.knots
        inner = np.column_stack([x[:-1], y[:-1], b[:-1], c[:-1], d[:-1]])
        ends = [[x[0], y[0], b[0], 0.0, 0.0]], [[x[-1], y[-1], b[-1], 0.0, 0.0]]
        return x, np.vstack([ends[0], inner, ends[1]])


def _fmm_spline(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(4, n) coefficients y, b, c, d of the FMM spline through (x, y)."""
    n = len(x)
    b, c, d = np.zeros(n), np.zeros(n), np.zeros(n)
    if n < 3:
        b[:] = (y[1] - y[0]) / (x[1] - x[0])
        return np.array([y, b, c, d])
    nm1 = n - 1
    d[0] = x[1] - x[0]
    c[1] = (y[1] - y[0]) / d[0]
    for i in range(1, nm1):
        d[i] = x[i + 1] - x[i]
        b[i] = 2.0 * (d[i - 1] + d[i])
        c[i + 1] = (y[i + 1] - y[i]) / d[i]
        c[i] = c[i + 1] - c[i]
    b[0], b[nm1] = -d[0], -d[n - 2]
    c[0] = c[nm1] = 0.0
    if n > 3:
        c[0] = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0])
        c[nm1] = c[n - 2] / (x[nm1] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4])
        c[0] = c[0] * d[0] ** 2 / (x[3] - x[0])
        c[nm1] = -c[nm1] * d[n - 2] ** 2 / (x[nm1] - x[n - 4])
    for i in range(1, n):
        t = d[i - 1] / b[i - 1]
        b[i] -= t * d[i - 1]
        c[i] -= t * c[i - 1]
    c[nm1] /= b[nm1]
    for i in range(n - 2, -1, -1):
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i]
    b[nm1] = (y[nm1] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[nm1])
    for i in range(nm1):
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i])
        d[i] = (c[i + 1] - c[i]) / d[i]
        c[i] = 3.0 * c[i]
    c[nm1] = 3.0 * c[nm1]
    d[nm1] = d[n - 2]
    return np.array([y, b, c, d])


def _numbers(element: ET.Element, tag: str, where: str) -> np.ndarray:
    try:
        return np.array([float(v) for v in (element.findtext(tag) or "").split()])
    except ValueError as err:
        raise ExotrajError(f"{where}: {tag} is not a list of numbers") from err


def read_function(parent: ET.Element | None, where: str) -> Function:
    """The function element inside ``parent`` (a TransformAxis or a coupler's function)."""
    element = None if parent is None else next(
        (e for e in parent.iter() if e.tag in _TAGS), None)
    if element is None:
        tags = [] if parent is None else sorted({e.tag for e in parent.iter()} - {parent.tag})
        raise ExotrajError(f"{where}: no supported function ({', '.join(_TAGS)}); found {tags}")
    if element.tag == "Constant":
        return Function("constant", _numbers(element, "value", where)[:1], np.zeros(0))
    if element.tag == "LinearFunction":
        coefficients = _numbers(element, "coefficients", where)
        if coefficients.shape != (2,):
            raise ExotrajError(f"{where}: a LinearFunction needs 2 coefficients")
        return Function("linear", coefficients, np.zeros(0))
    x, y = _numbers(element, "x", where), _numbers(element, "y", where)
    if len(x) != len(y) or len(x) < 2 or np.any(np.diff(x) <= 0):
        raise ExotrajError(f"{where}: a spline needs >= 2 increasing x with as many y")
    return Function("spline", _fmm_spline(x, y), x)
