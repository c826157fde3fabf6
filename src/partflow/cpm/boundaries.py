"""Boundary conditions of the 2x2 water-hammer systems (Hwang's slide "Boundary Condition").

At a boundary one invariant leaves the domain (``w-`` at the left end, ``w+`` at the right end)
and is interpolated there from the particles; the other enters and follows from the imposed
quantity with ``h = w+ + w-``, ``v = w+ - w-``:
a reservoir head ``h_B`` gives ``w_in = h_B - w_out``; a valve velocity ``v_B`` gives
``w+ = v_B + w-`` at the left end and ``w- = w+ - v_B`` at the right end.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from partflow.validation import check_real


@dataclass(frozen=True)
class FreeBoundary:
    """No condition: particles leave freely and the end state is continued (shock tubes)."""

    breakpoints: tuple[float, ...] = ()


@dataclass(frozen=True)
class HeadBoundary:
    """Imposed head ``h(x_B, t) = head(t)`` (a reservoir)."""

    head: Callable[[float], float]
    breakpoints: tuple[float, ...] = ()

    def incoming(self, w_out: float, t: float, at_left: bool) -> float:
        """``w_in = h_B(t) - w_out``."""
        return float(self.head(t)) - w_out


@dataclass(frozen=True)
class VelocityBoundary:
    """Imposed velocity ``v(x_B, t) = velocity(t)`` (a valve); ``breakpoints`` are the times where
    the law is discontinuous (the stepper lands on them)."""

    velocity: Callable[[float], float]
    breakpoints: tuple[float, ...] = field(default_factory=tuple)

    def incoming(self, w_out: float, t: float, at_left: bool) -> float:
        """``w+ = v_B + w-`` (left end) or ``w- = w+ - v_B`` (right end)."""
        vb = float(self.velocity(t))
        return vb + w_out if at_left else w_out - vb


Boundary = FreeBoundary | HeadBoundary | VelocityBoundary


def constant_head(head: float) -> HeadBoundary:
    """Reservoir at constant head."""
    value = check_real("head", head)
    return HeadBoundary(lambda t: value)


def periodic_head(mean: float, amplitude: float, omega: float) -> HeadBoundary:
    """Hwang's slide "Periodic Forcing": ``h(0, t) = h0 + a0 sin(omega t)``."""
    h0 = check_real("mean", mean)
    a0 = check_real("amplitude", amplitude)
    w = check_real("omega", omega, low=0.0)
    return HeadBoundary(lambda t: h0 + a0 * math.sin(w * t))


def closed_end() -> VelocityBoundary:
    """A closed end (a shut valve): ``v = 0`` at all times."""
    return VelocityBoundary(lambda t: 0.0)


def valve_closure(v0: float, t0: float = 0.0, closure_time: float = 0.0) -> VelocityBoundary:
    """Hwang's slide "Sudden Valve Closure" (``closure_time = 0``: ``v = v0`` for ``t < t0``, 0 after) and
    "Valve Closure Over Finite Time": ``v = v0/2 [1 + cos(pi (t - t0)/t_c)]`` for
    ``t0 < t < t0 + t_c``, 0 after."""
    v0 = check_real("v0", v0)
    t0 = check_real("t0", t0, low=0.0)
    tc = check_real("closure_time", closure_time, low=0.0)

    def velocity(t: float) -> float:
        if t < t0:
            return v0
        if t < t0 + tc:
            return 0.5 * v0 * (1.0 + math.cos(math.pi * (t - t0) / tc))
        return 0.0

    return VelocityBoundary(velocity, (t0,) if tc == 0.0 else ())
