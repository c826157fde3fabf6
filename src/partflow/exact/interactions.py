"""Exact solutions of isothermal shock interactions (front tracking's test cases for the seed's CPM).

Hwang's slide "Governing Equations (2)" with ``lambda = 0`` and "Shock Particle (1)". Each initial jump is
chosen on a shock curve (:func:`~partflow.exact.isothermal.isothermal_shock_partner`), so that it
emits exactly one shock. Until the shocks meet (or one reaches a wall) the solution is piecewise
constant; at the event point ``(x_e, t_e)`` the two states that remain on either side (the outer
states) form a new Riemann problem, so for ``t > t_e`` the solution is the self-similar Riemann
solution centred at ``(x_e, t_e)`` (:func:`~partflow.exact.isothermal.isothermal_riemann`), valid
until its waves meet anything else. At a wall the outer state on the wall side is the boundary
state (:func:`~partflow.exact.isothermal.isothermal_boundary_state`): the mirrored Riemann problem
for a closed end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.exact.isothermal import IsothermalRiemannSolution, isothermal_boundary_state, isothermal_riemann
from partflow.validation import check_finite_array, check_real

State = tuple[float, float]


def _single_shock(left: State, right: State, name: str) -> tuple[int, float]:
    """Family and speed of the one shock that the jump ``left | right`` emits (else raise)."""
    solution = isothermal_riemann(*left, *right)
    kinds = solution.wave_kinds
    tolerance = 1e-10 * (1.0 + abs(left[0]) + abs(right[0]))
    for family, other in ((0, right), (1, left)):
        if kinds[family] == "shock" and abs(solution.h_star - other[0]) <= tolerance \
                and abs(solution.v_star - other[1]) <= tolerance:
            return family, float(solution.shock_speeds[family])
    raise InvalidArgumentError(f"{name}: the jump {left} | {right} does not emit a single shock "
                               f"(waves {kinds}, middle state ({solution.h_star:g}, {solution.v_star:g}))")


@dataclass(frozen=True)
class ShockInteraction:
    """Piecewise-constant states ``states[0] | states[1] | ...`` separated by shocks from
    ``positions`` with ``speeds`` until ``event_time``; after it, ``after`` (a Riemann solution
    centred at ``(event_position, event_time)``) on ``x <= wall`` (``wall = inf`` without a wall)."""

    states: tuple[State, ...]
    positions: tuple[float, ...]
    families: tuple[int, ...]
    speeds: tuple[float, ...]
    event_time: float
    event_position: float
    after: IsothermalRiemannSolution
    wall: float = float("inf")

    def sample(self, x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(h, v)`` at ``x`` and time ``t >= 0``."""
        xq = check_finite_array("x", x, ndim=1)
        t = check_real("t", t, low=0.0)
        if t > self.event_time:
            return self.after.sample(xq, t - self.event_time)
        h = np.full(xq.size, self.states[0][0])
        v = np.full(xq.size, self.states[0][1])
        for state, x0, s in zip(self.states[1:], self.positions, self.speeds, strict=True):
            right = xq >= x0 + s * t
            h[right], v[right] = state
        return h, v

    def breakpoints(self, t: float) -> np.ndarray:
        """Where the solution at ``t`` is not smooth: the shocks, and after the event the shocks and
        fan edges of ``after`` (those up to the wall)."""
        t = check_real("t", t, low=0.0)
        if t <= self.event_time:
            return np.array([x0 + s * t for x0, s in zip(self.positions, self.speeds, strict=True)])
        out = self.after.breakpoints(t - self.event_time)
        return out[out <= self.wall]

    def shock_positions(self, t: float) -> list[float]:
        """Positions of the shocks at ``t`` (the outgoing shocks of ``after`` once ``t > event_time``)."""
        t = check_real("t", t, low=0.0)
        if t <= self.event_time:
            return [x0 + s * t for x0, s in zip(self.positions, self.speeds, strict=True)]
        out = [self.event_position + s * (t - self.event_time) for s in self.after.shock_speeds if s is not None]
        return [x for x in out if x <= self.wall]  # a wall reflection has no wave beyond the wall


def shock_collision(left: State, middle: State, right: State, x_first: float, x_second: float) -> ShockInteraction:
    """Two jumps ``left | middle`` at ``x_first`` and ``middle | right`` at ``x_second`` that each emit
    one shock, the first faster than the second: they meet at ``t_e = (x_2 - x_1)/(s_1 - s_2)``,
    ``x_e = x_1 + s_1 t_e``, and the Riemann problem ``left | right`` starts there (a head-on
    collision of a 2-shock with a 1-shock, or a 2-shock overtaking a 2-shock)."""
    x1 = check_real("x_first", x_first)
    x2 = check_real("x_second", x_second, low=x1, low_open=True)
    states = tuple((check_real("h", s[0]), check_real("v", s[1])) for s in (left, middle, right))
    f1, s1 = _single_shock(states[0], states[1], "left | middle")
    f2, s2 = _single_shock(states[1], states[2], "middle | right")
    if s1 <= s2:
        raise InvalidArgumentError(f"the shocks do not meet: speeds {s1:g} (left) <= {s2:g} (right)")
    te = (x2 - x1) / (s1 - s2)
    xe = x1 + s1 * te
    return ShockInteraction(states, (x1, x2), (f1, f2), (s1, s2), te, xe,
                            isothermal_riemann(*states[0], *states[2], xe))


def shock_reflection(left: State, ahead: State, x_shock: float, x_wall: float, *, head: float | None = None,
                     velocity: float | None = None) -> ShockInteraction:
    """A 2-shock from the jump ``left | ahead`` at ``x_shock`` runs into the wall at ``x_wall`` (the
    right end), where ``ahead`` must satisfy the wall condition (``h = head`` or ``v = velocity``).
    It arrives at ``t_e = (x_wall - x_shock)/s``; then the interior state ``left`` meets the wall:
    the reflected 1-wave connects it to the boundary state (for a closed end, the middle state of
    the mirrored problem ``left | (h_L, -v_L)``)."""
    xs = check_real("x_shock", x_shock)
    xw = check_real("x_wall", x_wall, low=xs, low_open=True)
    states = tuple((check_real("h", s[0]), check_real("v", s[1])) for s in (left, ahead))
    family, speed = _single_shock(states[0], states[1], "left | ahead")
    if family != 1:
        raise InvalidArgumentError(f"the jump {states[0]} | {states[1]} emits a 1-shock, which moves away from "
                                   "the right wall")
    condition = states[1][0] if head is not None else states[1][1]
    imposed = check_real("head" if head is not None else "velocity", head if head is not None else velocity)
    if abs(condition - imposed) > 1e-12 * (1.0 + abs(imposed)):
        raise InvalidArgumentError(f"the state ahead {states[1]} does not satisfy the wall condition {imposed:g}")
    wall_state = isothermal_boundary_state(*states[0], side="right", head=head, velocity=velocity)
    te = (xw - xs) / speed
    return ShockInteraction(states, (xs,), (family,), (speed,), te, xw,
                            isothermal_riemann(*states[0], *wall_state, xw), xw)
