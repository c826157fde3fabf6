"""Exact Riemann solver of the isothermal system in the seed's variables.

Hwang's slide "Governing Equations (2)" with ``lambda = 0``: ``h_t + v h_x + v_x = 0``,
``v_t + v v_x + h_x = 0``; conservation form (Hwang's slide "Shock Particle (1)")
``U = (e^h, e^h v)``, ``F = (e^h v, e^h v^2 + e^h)`` (isothermal gas, ``rho = e^h``, sound speed 1).
Across a 1-wave ``h + v`` is constant (rarefaction) or ``v_L - v_* = 2 sinh((h_* - h_L)/2)``
(shock, ``h_* > h_L``, speed ``v_L - e^{(h_* - h_L)/2}``); across a 2-wave ``h - v`` is constant
or ``v_* - v_R = 2 sinh((h_* - h_R)/2)`` (shock, speed ``v_R + e^{(h_* - h_R)/2}``). These follow
from the Rankine-Hugoniot relation with mass flux ``m^2 = rho_L rho_R``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from partflow.errors import InvalidArgumentError
from partflow.validation import check_choice, check_finite_array, check_integer, check_real

#: The states this module (and the CPM and FV runs of the isothermal system) accept: ``|h| <= 100`` and
#: ``|v| <= 100``, ``h = ln(rho)`` the log density and ``v`` the velocity in units of the sound speed
#: (the invariants ``(h -+ v)/2`` within the same bound). That is a density ratio up to ``e^200`` and
#: Mach 100, beyond any isothermal gas, while ``e^h (1 + v^2)`` of the conservation form and the
#: ``sinh``/``exp`` of the wave curves stay far from overflow (``e^100 ~ 2.7e43``; a state of 710
#: overflows ``e^h``, and ``v = 1e300`` the ``sinh`` of the shock curves).
STATE_LIMIT = 100.0
#: The bound of the wave functions (shock curves, boundary states, wave kinds): every middle and
#: wall state reached from data within :data:`STATE_LIMIT` lies within it (``|v_*| <= 300``,
#: ``-200 <= h_* <= 110``), and ``e^{(h_b - h_a)/2} <= e^{400}`` stays finite.
WAVE_LIMIT = 4.0 * STATE_LIMIT


def check_state(name: str, value: object, limit: float = STATE_LIMIT) -> float:
    """``value`` as a float in ``[-limit, limit]`` (default :data:`STATE_LIMIT`)."""
    return check_real(name, value, low=-limit, high=limit)


def _velocity_after_1_wave(h: float, h_left: float, v_left: float) -> float:
    if h > h_left:
        return v_left - 2.0 * math.sinh(0.5 * (h - h_left))
    return v_left - (h - h_left)


def _velocity_before_2_wave(h: float, h_right: float, v_right: float) -> float:
    if h > h_right:
        return v_right + 2.0 * math.sinh(0.5 * (h - h_right))
    return v_right + (h - h_right)


def isothermal_wave(family: int, h_left: float, v_left: float, h_right: float,
                    v_right: float) -> tuple[str, float | None]:
    """Kind and speed of the ``family``-wave (0: the 1-wave, 1: the 2-wave) that joins ``(h_L, v_L)``
    to ``(h_R, v_R)``, two states on one wave curve of that family (the exact wave curves above).

    A 1-wave is a shock when it compresses, ``h_R > h_L`` (speed ``v_L - e^{(h_R - h_L)/2}``), a
    2-wave when ``h_L > h_R`` (speed ``v_R + e^{(h_L - h_R)/2}``); otherwise (or with equal states)
    the wave is a rarefaction and has no single speed (``None``). Returns ``(kind, speed)``.
    """
    k = check_integer("family", family, minimum=0, maximum=1)
    hl, vl, hr, vr = (check_state(name, value, WAVE_LIMIT) for name, value in
                      (("h_left", h_left), ("v_left", v_left), ("h_right", h_right), ("v_right", v_right)))
    if k == 0 and hr > hl:
        return "shock", vl - math.exp(0.5 * (hr - hl))
    if k == 1 and hl > hr:
        return "shock", vr + math.exp(0.5 * (hl - hr))
    return "rarefaction", None


@dataclass(frozen=True)
class IsothermalRiemannSolution:
    """The self-similar solution; ``sample(x, t)`` returns ``(h, v)``."""

    h_left: float
    v_left: float
    h_right: float
    v_right: float
    h_star: float
    v_star: float
    x0: float

    def _waves(self) -> tuple[tuple[str, float | None], tuple[str, float | None]]:
        return (isothermal_wave(0, self.h_left, self.v_left, self.h_star, self.v_star),
                isothermal_wave(1, self.h_star, self.v_star, self.h_right, self.v_right))

    @property
    def wave_kinds(self) -> tuple[str, str]:
        """``("shock" | "rarefaction")`` of the 1-wave and the 2-wave (:func:`isothermal_wave`)."""
        first, second = self._waves()
        return first[0], second[0]

    @property
    def shock_speeds(self) -> tuple[float | None, float | None]:
        """Speeds of the 1- and 2-shock (``None`` for a rarefaction)."""
        first, second = self._waves()
        return first[1], second[1]

    def breakpoints(self, t: float) -> np.ndarray:
        """Where the solution at ``t > 0`` is not smooth: the shocks and the edges of the fans."""
        t = check_real("t", t, low=0.0, low_open=True)
        s1, s2 = self.shock_speeds
        speeds = [s1] if s1 is not None else [self.v_left - 1.0, self.v_star - 1.0]
        speeds += [s2] if s2 is not None else [self.v_star + 1.0, self.v_right + 1.0]
        return self.x0 + t * np.array(speeds)

    def sample(self, x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(h, v)`` at positions ``x`` and time ``t > 0``."""
        xq = check_finite_array("x", x, ndim=1)
        t = check_real("t", t, low=0.0, low_open=True)
        xi = (xq - self.x0) / t
        h = np.full_like(xi, self.h_star)
        v = np.full_like(xi, self.v_star)
        s1, s2 = self.shock_speeds
        if s1 is not None:
            left = xi < s1
        else:
            head, tail = self.v_left - 1.0, self.v_star - 1.0
            left = xi < head
            fan = (xi >= head) & (xi < tail)
            v = np.where(fan, xi + 1.0, v)
            h = np.where(fan, self.h_left + self.v_left - (xi + 1.0), h)
        if s2 is not None:
            right = xi >= s2
        else:
            tail, head = self.v_star + 1.0, self.v_right + 1.0
            right = xi > head
            fan = (xi > tail) & (xi <= head)
            v = np.where(fan, xi - 1.0, v)
            h = np.where(fan, self.h_right - self.v_right + (xi - 1.0), h)
        h = np.where(left, self.h_left, np.where(right, self.h_right, h))
        v = np.where(left, self.v_left, np.where(right, self.v_right, v))
        return h, v


def isothermal_riemann(h_left: float, v_left: float, h_right: float, v_right: float,
                       x0: float = 0.0) -> IsothermalRiemannSolution:
    """Solve the Riemann problem ``(h_L, v_L) | (h_R, v_R)`` at ``x0`` for states within :data:`STATE_LIMIT`.

    The middle head ``h_*`` is the root of ``phi_1(h) = phi_2(h)`` (``phi_1`` decreasing,
    ``phi_2`` increasing, so the root is unique), found by Brent's method to round-off.
    """
    hl = check_state("h_left", h_left)
    vl = check_state("v_left", v_left)
    hr = check_state("h_right", h_right)
    vr = check_state("v_right", v_right)
    x0 = check_real("x0", x0)

    def gap(h: float) -> float:
        return _velocity_after_1_wave(h, hl, vl) - _velocity_before_2_wave(h, hr, vr)

    lo = min(hl, hr, 0.5 * (vl - vr + hl + hr)) - 1.0
    hi = max(hl, hr) + 1.0
    while gap(hi) > 0.0:
        hi += 2.0 * (hi - lo)
    h_star = brentq(gap, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500)
    v_star = _velocity_after_1_wave(h_star, hl, vl)
    return IsothermalRiemannSolution(hl, vl, hr, vr, float(h_star), float(v_star), x0)


def isothermal_shock_partner(h_ahead: float, v_ahead: float, h_behind: float, family: int) -> tuple[float, float]:
    """State behind a ``family``-shock (0: the 1-shock, 1: the 2-shock) running into ``(h_ahead, v_ahead)``.

    Rankine-Hugoniot with Lax's condition (``h_behind > h_ahead``): a 2-shock has the state ahead on
    its right, ``v_behind = v_ahead + 2 sinh((h_behind - h_ahead)/2)``, speed
    ``v_ahead + e^{(h_behind - h_ahead)/2}``; a 1-shock has it on its left,
    ``v_behind = v_ahead - 2 sinh((h_behind - h_ahead)/2)``, speed ``v_ahead - e^{(h_behind - h_ahead)/2}``.
    Returns ``(v_behind, speed)``.
    """
    ha = check_state("h_ahead", h_ahead, WAVE_LIMIT)
    va = check_state("v_ahead", v_ahead, WAVE_LIMIT)
    hb = check_real("h_behind", h_behind, low=ha, high=WAVE_LIMIT, low_open=True)
    sign = -1.0 if check_integer("family", family, minimum=0, maximum=1) == 0 else 1.0
    return va + sign * 2.0 * math.sinh(0.5 * (hb - ha)), va + sign * math.exp(0.5 * (hb - ha))


def isothermal_shock_from_invariant(h_ahead: float, v_ahead: float, w_behind: float,
                                    family: int) -> tuple[float, float, float]:
    """The ``family``-shock (0: the 1-shock, 1: the 2-shock) that runs into ``(h_ahead, v_ahead)`` and
    leaves behind it the invariant of its own family ``w_behind`` (``w- = (h - v)/2`` behind a
    1-shock, ``w+ = (h + v)/2`` behind a 2-shock: the invariant that runs into the shock from behind).

    On the shock curve of :func:`isothermal_shock_partner` the head jump ``d = h_behind - h_ahead``
    solves ``d + 2 sinh(d/2) = 2 (w_behind - w_ahead)`` (increasing in ``d``, so the root is unique; it
    lies between 0 and half the right side), found by Brent's method. ``d > 0`` is a compressive
    (Lax) shock; ``d <= 0`` continues the same Rankine-Hugoniot curve (an expansion shock, which the
    caller must not keep). Returns ``(h_behind, v_behind, speed)``."""
    ha = check_state("h_ahead", h_ahead, WAVE_LIMIT)
    va = check_state("v_ahead", v_ahead, WAVE_LIMIT)
    wb = check_state("w_behind", w_behind, WAVE_LIMIT)
    k = check_integer("family", family, minimum=0, maximum=1)
    sign = -1.0 if k == 0 else 1.0
    right_side = 2.0 * wb - (ha + sign * va)  # 2 (w_behind - w_ahead)
    if right_side == 0.0:
        d = 0.0
    else:
        lo, hi = sorted((0.0, 0.5 * right_side))
        d = float(brentq(lambda z: z + 2.0 * math.sinh(0.5 * z) - right_side, lo, hi, xtol=1e-300,
                         rtol=4 * np.finfo(float).eps, maxiter=500))
    return ha + d, va + sign * 2.0 * math.sinh(0.5 * d), va + sign * math.exp(0.5 * d)


def isothermal_boundary_state(h_inside: float, v_inside: float, *, side: str, head: float | None = None,
                              velocity: float | None = None) -> tuple[float, float]:
    """Boundary Riemann problem: the wall state reached from the interior state by one wave of the
    family that enters the domain (the 2-wave at the ``"left"`` end, the 1-wave at the ``"right"`` end)
    such that the imposed ``head`` (a reservoir, ``h = h_B``) or ``velocity`` (a valve or closed end,
    ``v = v_B``) holds. At the right end the wall state lies on the 1-wave curve through the interior
    state, ``v = phi_1(h)`` (decreasing), at the left end on the 2-wave curve ``v = phi_2(h)``
    (increasing); a velocity gives ``h`` as the unique root (Brent). For a closed end (``v_B = 0``)
    this is the middle state of the mirrored Riemann problem ``(h, v) | (h, -v)``. The wave must enter
    the domain: the incoming characteristic speed at the wall must point inwards (subsonic flow).
    Returns ``(h_wall, v_wall)``."""
    hi = check_state("h_inside", h_inside, WAVE_LIMIT)
    vi = check_state("v_inside", v_inside, WAVE_LIMIT)
    side = check_choice("side", side, ("left", "right"))
    if (head is None) == (velocity is None):
        raise InvalidArgumentError("give exactly one of head and velocity")

    def curve(h: float) -> float:
        return _velocity_after_1_wave(h, hi, vi) if side == "right" else _velocity_before_2_wave(h, hi, vi)

    if head is not None:
        h_wall = check_state("head", head, WAVE_LIMIT)
        v_wall = curve(h_wall)
    else:
        v_wall = check_state("velocity", velocity, WAVE_LIMIT)
        sign = 1.0 if side == "right" else -1.0  # phi_1 decreases, phi_2 increases in h

        def gap(h: float) -> float:
            return sign * (curve(h) - v_wall)

        lo, hi_h = hi - 1.0, hi + 1.0
        while gap(lo) < 0.0:
            lo -= 2.0 * (hi_h - lo)
        while gap(hi_h) > 0.0:
            hi_h += 2.0 * (hi_h - lo)
        h_wall = float(brentq(gap, lo, hi_h, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=500))
    inward = -1.0 if side == "right" else 1.0  # the entering family's speed v -+ 1 must point inwards
    for name, v in (("wall", v_wall), ("interior", vi)):
        if inward * (v + inward) <= 0.0:
            raise InvalidArgumentError(f"the {name} velocity v = {v:g} at the {side} end is sonic or supersonic "
                                       "(|v| < 1 needed): the reflected wave would not enter the domain")
    return float(h_wall), float(v_wall)
