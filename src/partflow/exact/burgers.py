"""Exact solutions of Burgers' equation ``u_t + (u^2/2)_x = 0`` (Hwang's slide "Burger's Equation (1)-(2)").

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


def burgers_merging_shocks_positions(t: float, *, states: tuple[float, float, float],
                                     jumps: tuple[float, float]) -> list[float]:
    """Shock positions at ``t`` for ``u0 = u_0 | u_1 | u_2`` (``u_0 > u_1 > u_2``) with jumps at ``x_1 < x_2``.

    The two shocks move with the Rankine-Hugoniot speeds ``s_1 = (u_0 + u_1)/2 > s_2 = (u_1 + u_2)/2``
    and meet at ``t_m = (x_2 - x_1)/(s_1 - s_2)``, ``x_m = x_1 + s_1 t_m``; from there one shock
    ``u_0 | u_2`` moves with ``(u_0 + u_2)/2``. Returns ``[x_1 + s_1 t, x_2 + s_2 t]`` before ``t_m``,
    ``[x_m + (u_0 + u_2)(t - t_m)/2]`` from ``t_m`` on.
    """
    t = check_real("t", t, low=0.0)
    u0, u1, u2 = (check_real(f"states[{k}]", v) for k, v in enumerate(states))
    x1, x2 = (check_real(f"jumps[{k}]", v) for k, v in enumerate(jumps))
    if not (u0 > u1 > u2):
        raise InvalidArgumentError(f"states = {states} must decrease strictly (two shocks)")
    if not x1 < x2:
        raise InvalidArgumentError(f"jumps = {jumps} must increase strictly")
    s1, s2 = 0.5 * (u0 + u1), 0.5 * (u1 + u2)
    t_meet = (x2 - x1) / (s1 - s2)
    if t < t_meet:
        return [x1 + s1 * t, x2 + s2 * t]
    return [x1 + s1 * t_meet + 0.5 * (u0 + u2) * (t - t_meet)]


def burgers_merging_shocks(x: np.ndarray, t: float, *, states: tuple[float, float, float],
                           jumps: tuple[float, float]) -> np.ndarray:
    """Exact solution of two shocks that merge (:func:`burgers_merging_shocks_positions`):
    piecewise constant, ``u_0`` left of the first shock, ``u_1`` between, ``u_2`` right of the last;
    the value exactly at a shock is the right one."""
    xq = check_finite_array("x", x, ndim=1)
    shocks = burgers_merging_shocks_positions(t, states=states, jumps=jumps)
    if len(shocks) == 2:
        return np.where(xq < shocks[0], states[0], np.where(xq < shocks[1], states[1], states[2])).astype(float)
    return np.where(xq < shocks[0], states[0], states[2]).astype(float)
