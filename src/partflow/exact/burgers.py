"""Exact solutions of Burgers' equation ``u_t + (u^2/2)_x = 0`` (seed "Burger's Equation (1)-(2)").

Along characteristics ``x = xi + u0(xi) t`` the value ``u = u0(xi)`` is constant; a shock
moves with the Rankine-Hugoniot speed ``sigma = (u_L + u_R)/2``.
"""

from __future__ import annotations

import math

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.validation import check_finite_array, check_real


def burgers_riemann(x: np.ndarray, t: float, *, u_left: float, u_right: float, x0: float = 0.0) -> np.ndarray:
    """Riemann solution from ``u_left | u_right`` at ``x0``: a shock at ``x0 + (u_L + u_R) t/2``
    if ``u_left > u_right``, otherwise the fan ``u = (x - x0)/t`` between ``u_left`` and ``u_right``.
    The value exactly at a shock is ``u_right``."""
    xq = check_finite_array("x", x, ndim=1)
    t = check_real("t", t, low=0.0)
    ul = check_real("u_left", u_left)
    ur = check_real("u_right", u_right)
    x0 = check_real("x0", x0)
    if ul > ur:
        return np.where(xq < x0 + 0.5 * (ul + ur) * t, ul, ur)
    if t == 0.0:
        return np.where(xq < x0, ul, ur)
    return np.clip((xq - x0) / t, ul, ur)


def burgers_linear_profile(x: np.ndarray, t: float, *, slope: float = -1.0) -> np.ndarray:
    """``u0 = slope * x`` gives ``u = slope * x / (1 + slope t)``; for ``slope < 0`` all
    characteristics focus at ``x = 0`` when ``t = -1/slope`` (seed: ``u0 = -x``, focus at ``t = 1``)."""
    xq = check_finite_array("x", x, ndim=1)
    a = check_real("slope", slope)
    t = check_real("t", t, low=0.0)
    if 1.0 + a * t <= 0.0:
        raise InvalidArgumentError(f"t = {t:g} is at or beyond the focus time {-1.0 / a:g} of slope {a:g}")
    return a * xq / (1.0 + a * t)


def burgers_sine_shock_time() -> float:
    """Breaking time ``t_b = 1/max(-u0') = 1/(2 pi)`` of ``u0 = sin(2 pi x)``."""
    return 1.0 / (2.0 * math.pi)


def burgers_sine(x: np.ndarray, t: float, *, iterations: int = 80) -> np.ndarray:
    """Exact periodic solution of ``u0 = sin(2 pi x)`` on ``[0, 1)``, before and after the shock.

    For ``x`` in ``(0, 1/2)`` the foot ``xi`` solves ``xi + t sin(2 pi xi) = x`` on the branch
    ``[0, xi*]`` where ``g(xi) = xi + t sin(2 pi xi)`` increases (``xi* = 1/2`` before breaking,
    ``cos(2 pi xi*) = -1/(2 pi t)`` after); odd symmetry ``u(1 - x) = -u(x)`` gives the rest. After
    ``t_b = 1/(2 pi)`` a stationary shock sits at ``x = 1/2`` (and its image at ``x = 0``); the value
    returned exactly at ``x = 1/2`` is 0. Solved by bisection to round-off.
    """
    xq = check_finite_array("x", x, ndim=1)
    t = check_real("t", t, low=0.0)
    y = np.mod(xq, 1.0)
    mirrored = y > 0.5
    z = np.where(mirrored, 1.0 - y, y)
    top = 0.5 if 2.0 * math.pi * t <= 1.0 else math.acos(-1.0 / (2.0 * math.pi * t)) / (2.0 * math.pi)
    lo = np.zeros_like(z)
    hi = np.full_like(z, top)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        below = mid + t * np.sin(2.0 * math.pi * mid) < z
        lo = np.where(below, mid, lo)
        hi = np.where(below, hi, mid)
    u = np.sin(2.0 * math.pi * 0.5 * (lo + hi))
    u = np.where(mirrored, -u, u)
    return np.where((z == 0.5) | (z == 0.0), 0.0, u)
