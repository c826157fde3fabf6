"""Exact solution of frictionless linear water hammer (Hwang's slide "Sudden Valve Closure", linearised).

With ``|v| << 1`` and ``lambda = 0`` the seed's system becomes ``h_t + v_x = 0``,
``v_t + h_x = 0``: the invariants ``w+- = (h +- v)/2`` travel unchanged at speeds ``+-1``. On
``[0, 1]`` with the reservoir ``h(0, t) = h_0`` (``w+ = h_0 - w-``) and the valve ``v(1, t) = v_B(t)``
(``w- = w+ - v_B``), tracing every characteristic back through its reflections to ``t = 0``
gives the exact piecewise solution; for a sudden closure the valve head is a square wave of
amplitude ``v_0`` (Joukowsky: ``Delta h = a Delta V / g`` is ``Delta h = Delta v`` here) and period
``4L/a = 4``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from partflow.validation import check_finite_array, check_real


def linear_acoustic_riemann(h_left: float, v_left: float, h_right: float, v_right: float) -> tuple[float, float]:
    """Middle state of the Riemann problem ``(h_L, v_L) | (h_R, v_R)`` of ``h_t + v_x = 0``,
    ``v_t + h_x = 0``: ``w+ = (h_L + v_L)/2`` comes from the left along speed ``+1``, ``w- = (h_R - v_R)/2``
    from the right along ``-1`` (both waves are contacts), so ``h_* = w+ + w-``, ``v_* = w+ - w-``."""
    w_plus = 0.5 * (check_real("h_left", h_left) + check_real("v_left", v_left))
    w_minus = 0.5 * (check_real("h_right", h_right) - check_real("v_right", v_right))
    return w_plus + w_minus, w_plus - w_minus


def linear_water_hammer(x: np.ndarray, t: float, *, h_reservoir: float, v_initial: float,
                        valve_velocity: Callable[[np.ndarray], np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(h, v)`` at ``x`` in ``[0, 1]`` and time ``t`` from the uniform start ``h = h_reservoir``,
    ``v = v_initial`` (which must agree with ``valve_velocity(0)``)."""
    xq = check_finite_array("x", x, ndim=1)
    t = check_real("t", t, low=0.0)
    h0 = check_real("h_reservoir", h_reservoir)
    v0 = check_real("v_initial", v_initial)
    w_plus_initial = 0.5 * (h0 + v0)
    w_minus_initial = 0.5 * (h0 - v0)

    def w_plus(position: np.ndarray, time: np.ndarray) -> np.ndarray:
        out = np.full_like(time, w_plus_initial)
        left_at = time - position
        later = left_at > 0.0
        if np.any(later):
            out[later] = h0 - w_minus(np.zeros(int(later.sum())), left_at[later])
        return out

    def w_minus(position: np.ndarray, time: np.ndarray) -> np.ndarray:
        out = np.full_like(time, w_minus_initial)
        left_at = time - (1.0 - position)
        later = left_at > 0.0
        if np.any(later):
            tb = left_at[later]
            out[later] = w_plus(np.ones(tb.size), tb) - np.asarray(valve_velocity(tb), dtype=float)
        return out

    times = np.full_like(xq, t)
    wp = w_plus(xq.copy(), times)
    wm = w_minus(xq.copy(), times)
    return wp + wm, wp - wm


def forced_response(x: np.ndarray, t: float, *, h0: float, friction: float, amplitude: float,
                    omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Periodic state of linear water hammer with friction ``lambda`` forced by
    ``h(0, t) = h0 + a0 sin(omega t)``, ``h(1, t) = 0``: ``h = h0 (1 - x) + Im(H e^{i omega t})``,
    ``v = h0/lambda + Im(V e^{i omega t})`` with ``H = a0 sinh(k (1 - x))/sinh k``,
    ``k^2 = i omega (i omega + lambda)``, ``V = -H'/(i omega + lambda)`` (transients excluded)."""
    k = np.sqrt(1j * omega * (1j * omega + friction))
    big_h = amplitude * np.sinh(k * (1.0 - x)) / np.sinh(k)
    big_v = amplitude * k * np.cosh(k * (1.0 - x)) / np.sinh(k) / (1j * omega + friction)
    phase = np.exp(1j * omega * t)
    return h0 * (1.0 - x) + np.imag(big_h * phase), h0 / friction + np.imag(big_v * phase)


