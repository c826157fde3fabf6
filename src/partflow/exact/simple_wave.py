"""Exact simple wave of the isothermal system before it breaks (Hwang's slide "Governing Equations (2)",
``lambda = 0``, and "Characteristic Analyses (3)").

If ``w- = (h - v)/2`` is constant, ``w0`` say, it stays so (it is carried unchanged along the
1-characteristics), and ``w+ = (h + v)/2`` is carried along 2-characteristics at the speed
``lambda_2 = v + 1 = w+ - w0 + 1``, constant on each: ``w+(x, t) = w+(xi, 0)`` with
``x = xi + (w+(xi, 0) - w0 + 1) t``. While these straight lines do not cross (``t`` below the breaking
time ``1/max(-d w+/dx)``) the foot ``xi`` is the unique root (``g(xi) = xi + lambda(xi) t - x``
increases), found by bisection to round-off.

The hump used by the studies is ``w+(x, 0) = A (1 - ((x - c)/s)^2)^4`` on ``|x - c| < s`` (0 outside,
three times continuously differentiable) with ``w- = 0``, so ``h = v = w+``.
"""

from __future__ import annotations

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.validation import check_finite_array, check_real


def hump(x: np.ndarray, *, amplitude: float, centre: float, half_width: float) -> np.ndarray:
    """``A (1 - ((x - c)/s)^2)^4`` for ``|x - c| < s``, else 0."""
    y = (np.asarray(x, dtype=float) - centre) / half_width
    return np.where(np.abs(y) < 1.0, amplitude * (1.0 - y * y) ** 4, 0.0)


def hump_breaking_time(*, amplitude: float, half_width: float) -> float:
    """``1/max(-w')``: the steepest slope of the hump is ``8 A/s y (1 - y^2)^3`` at ``y^2 = 1/7``."""
    a = check_real("amplitude", amplitude, low=0.0, low_open=True)
    s = check_real("half_width", half_width, low=0.0, low_open=True)
    y = 1.0 / np.sqrt(7.0)
    return float(1.0 / (8.0 * a / s * y * (1.0 - y * y) ** 3))


def isothermal_simple_wave(x: np.ndarray, t: float, *, amplitude: float, centre: float, half_width: float,
                           w_minus: float = 0.0, iterations: int = 90) -> tuple[np.ndarray, np.ndarray]:
    """``(h, v)`` of the 2-simple wave with ``w+(x, 0) = w_minus + hump(x)`` and ``w- = w_minus`` at
    ``x`` and ``0 <= t`` below the breaking time (else :class:`InvalidArgumentError`)."""
    xq = check_finite_array("x", x, ndim=1)
    t = check_real("t", t, low=0.0)
    a = check_real("amplitude", amplitude, low=0.0, low_open=True)
    c = check_real("centre", centre)
    s = check_real("half_width", half_width, low=0.0, low_open=True)
    w0 = check_real("w_minus", w_minus)
    t_b = hump_breaking_time(amplitude=a, half_width=s)
    if t >= t_b:
        raise InvalidArgumentError(f"t = {t:g} is at or after the breaking time {t_b:g} of the simple wave")
    lo = xq - (a + 1.0) * t  # the speed w+ - w0 + 1 lies in [1, 1 + A]
    hi = xq - t
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        below = mid + (hump(mid, amplitude=a, centre=c, half_width=s) + 1.0) * t < xq
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    w_plus = w0 + hump(0.5 * (lo + hi), amplitude=a, centre=c, half_width=s)
    return w_plus + w0, w_plus - w0
