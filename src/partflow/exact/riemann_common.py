"""Parts shared by the exact Riemann solvers of :mod:`partflow.exact.euler` and
:mod:`partflow.exact.shallow_water`: the star-state equation, solved by a safeguarded Newton iteration, and
the sampling of a self-similar solution made of regions ordered in ``xi = x/t``.

Both :mod:`partflow.exact.euler` (star pressure) and :mod:`partflow.exact.shallow_water` (star depth) solve
``f(q) = f_L(q) + f_R(q) + (u_R - u_L) = 0`` for ``q > 0``, where each ``f_K`` joins the rarefaction branch
(``q <= q_K``) to the shock branch (``q > q_K``) with a continuous slope. ``f`` is increasing and concave
(Toro, *Riemann Solvers and Numerical Methods for Fluid Dynamics*, 3rd ed., sec. 4.3.1), so a Newton step
from either side lands at or left of the root and the iterates then rise monotonically to it. The solvers
iterate only when a shock is present, so the root lies above ``min(q_L, q_R) > 0``; the bracket
``(lo, hi)`` with ``f(lo) < 0 <= f(hi)`` is kept all along, and a step that would leave it (only the first
one from the right can) is replaced by the bracket's geometric midpoint, which keeps ``q > 0``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from partflow.validation import check_finite_array, check_real

State = tuple[np.ndarray, ...]

_EPS = float(np.finfo(float).eps)
_MAX_ITERATIONS = 500


def increasing_root(function: Callable[[float], tuple[float, float]], start: float, lower: float,
                    upper: float) -> float:
    """Root of an increasing ``f`` in ``(lower, upper]``; ``function(q)`` returns ``(f(q), f'(q))``.

    ``f(lower) < 0`` (``lower > 0``) and ``f(upper) >= 0`` (``upper`` is doubled until it holds); ``start``
    in ``(lower, upper]`` is the first iterate. Stops when a Newton step changes ``q`` by at most
    ``4 eps q`` or the bracket has shrunk to that width, so the root is correct to a few ulps.
    """
    lo, hi = lower, upper
    value, _ = function(hi)
    while value < 0.0:
        lo, hi = hi, 2.0 * hi
        value, _ = function(hi)
    q = start if lo < start <= hi else hi
    for _ in range(_MAX_ITERATIONS):
        value, slope = function(q)
        if value == 0.0:
            return q
        if value < 0.0:
            lo = q
        else:
            hi = q
        step = q - value / slope
        if not lo < step < hi:
            step = math.sqrt(lo * hi)
        if abs(step - q) <= 4.0 * _EPS * step or hi - lo <= 4.0 * _EPS * hi:
            return float(step)
        q = float(step)
    raise RuntimeError(f"the star-state iteration did not converge in {_MAX_ITERATIONS} steps (q = {q!r})")


def star_velocity(u_left: float, f_left: float, u_right: float, f_right: float) -> float:
    """``u_*`` from the root ``q_*``: ``u_L - f_L(q_*)`` and ``u_R + f_R(q_*)`` agree there, and the one of the
    side with the smaller terms (``|u_K| + |f_K|``) is taken, so that its wave's jump conditions hold to the
    round-off of its own size even where the other side is far faster or stronger."""
    if abs(u_left) + abs(f_left) <= abs(u_right) + abs(f_right):
        return u_left - f_left
    return u_right + f_right


def select_regions(xi: np.ndarray, regions: list[tuple[float, State]], last: State) -> State:
    """The fields of a self-similar solution at ``xi``: ``regions`` lists ``(upper edge, fields)`` from left
    to right, each region reaching from the edge before it (inclusive) to its own (exclusive); ``last`` lies
    right of the last edge. An empty region (edge not above the one before) is skipped."""
    conditions = [xi < edge for edge, _ in regions]
    return tuple(np.select(conditions, [fields[k] for _, fields in regions], last[k]) for k in range(len(last)))


def constant_fields(xi: np.ndarray, *values: float) -> State:
    """Uniform fields of the given ``values``, shaped like ``xi``."""
    return tuple(np.full_like(xi, value) for value in values)


@dataclass(frozen=True)
class RiemannWaves:
    """The wave pattern of a self-similar solution of a two-wave Riemann problem (with a contact between
    for the gas), centred at ``x0``.

    ``left_wave``/``right_wave`` are ``"shock"``, ``"rarefaction"`` or ``"none"`` (the side that is empty,
    vacuum or dry bed, from the start); ``left_speeds = (head, tail)`` and ``right_speeds = (tail, head)``
    are the edges of each wave (both the shock speed for a shock). ``u_star_left``/``u_star_right`` are the
    velocities next to the left and the right wave: equal, the star velocity, unless an empty region lies
    between them, whose fronts then move at these speeds.
    """

    left_wave: str
    right_wave: str
    left_speeds: tuple[float, float]
    right_speeds: tuple[float, float]
    u_star_left: float
    u_star_right: float
    x0: float

    def breakpoints(self, t: float) -> np.ndarray:
        """Positions at ``t > 0`` where the solution is not smooth: shocks, fan edges, contact, fronts (sorted)."""
        t = check_real("t", t, low=0.0, low_open=True)
        speeds = [*self.left_speeds, self.u_star_left, self.u_star_right, *self.right_speeds]
        return self.x0 + t * np.unique(np.array(speeds))

    def similarity(self, x: np.ndarray, t: float) -> np.ndarray:
        """``xi = (x - x0) / t`` at positions ``x`` (any shape, finite) and time ``t > 0``."""
        xq = check_finite_array("x", x)
        t = check_real("t", t, low=0.0, low_open=True)
        return (xq - self.x0) / t
