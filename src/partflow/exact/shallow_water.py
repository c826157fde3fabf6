"""Exact Riemann solver of the shallow-water equations, dry bed included, and the moving hydraulic jump.

Issue 18 "Open channel" and "Tidal bore" (seed CPM slides of those titles). Depth ``h``, velocity ``u``,
gravity ``g``, celerity ``c = sqrt(g h)``; conservation form

    U = (h, h u),    F(U) = (h u, h u^2 + g h^2 / 2).

The star depth ``h_*`` (between the 1-wave and the 2-wave) is the root of

    f(h) = f_L(h) + f_R(h) + (u_R - u_L) = 0,
    f_K(h) = (h - h_K) sqrt(g (h + h_K) / (2 h h_K))      for h > h_K  (shock, a bore),
    f_K(h) = 2 (sqrt(g h) - c_K)                          for h <= h_K (rarefaction),

and ``u_* = u_L - f_L(h_*) = u_R + f_R(h_*)`` (:func:`partflow.exact.riemann_common.star_velocity`). The
two-rarefaction depth

    h_TR = ((c_L + c_R) / 2 - (u_R - u_L) / 4)^2 / g

is ``h_*`` when it is at most ``min(h_L, h_R)`` (then ``u_* = (u_L + u_R) / 2 + c_L - c_R``) and an upper bound
of ``h_*`` otherwise (a shock branch lies above the rarefaction branch continued past ``h_K``). Then ``f``,
increasing and concave, is solved by Newton's iteration in ``(min(h_L, h_R), h_TR]``
(:func:`partflow.exact.riemann_common.increasing_root`) from the two-shock depth
``h_TS = (q_L h_L + q_R h_R - (u_R - u_L)) / (q_L + q_R)``, ``q_K = sqrt(g (h_TR + h_K) / (2 h_TR h_K))``.

A left shock moves at ``S_L = u_L - c_L sqrt(h_* (h_* + h_L) / (2 h_L^2))``, a right one at
``S_R = u_R + c_R sqrt(h_* (h_* + h_R) / (2 h_R^2))``. A left rarefaction spans ``u_L - c_L <= xi <= u_* - c_*``
(``xi = x/t``, ``c_* = sqrt(g h_*)``) with ``u = (u_L + 2 c_L + 2 xi) / 3``, ``c = (u_L + 2 c_L - xi) / 3``; a right
one spans ``u_* + c_* <= xi <= u_R + c_R`` with ``u = (u_R - 2 c_R + 2 xi) / 3``, ``c = (2 c_R - u_R + xi) / 3``.
Sampling in ``xi`` holds a transcritical fan (one that contains ``xi = 0``, where ``u = c``) as any other.

Dry bed (``h = 0``; its velocity is not used). Against a dry bed on the right the left fan ends at the front
``u_L + 2 c_L`` (Ritter's dam break: ``h = (2 c_L - x/t)^2 / (9 g)`` for ``u_L = 0``); against one on the left
the right fan ends at ``u_R - 2 c_R``. Two wet states draw a dry bed between them when the depth positivity
condition fails, ``2 (c_L + c_R) <= u_R - u_L``. In a dry region ``sample`` returns ``h = 0`` and ``u = x/t``
(the fronts' speed), so ``u`` stays continuous.

Moving hydraulic jump (:func:`bore`): in the frame of a bore of speed ``w`` the flow enters from the side of
the shallow water at Froude number ``Fr = |u_1 - w| / sqrt(g h_1)`` and the depth ratio is Belanger's

    h_2 / h_1 = (sqrt(1 + 8 Fr^2) - 1) / 2,

equivalent to the mass and momentum jump conditions ``(u_1 - w)^2 = g h_2 (h_1 + h_2) / (2 h_1)`` and
``h_2 (u_2 - w) = h_1 (u_1 - w)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.exact.riemann_common import (
    RiemannWaves,
    State,
    constant_fields,
    increasing_root,
    select_regions,
    star_velocity,
)
from partflow.validation import check_choice, check_real


@dataclass(frozen=True)
class ShallowWaterRiemannSolution(RiemannWaves):
    """The self-similar solution of one Riemann problem; ``sample(x, t)`` returns ``(h, u)``.

    The waves are described as in :class:`partflow.exact.riemann_common.RiemannWaves`; ``u_star_left`` and
    ``u_star_right`` are the star velocity without a dry bed and the speeds of the wet-dry fronts with one,
    where ``h_star`` is zero. ``dry`` is ``"none"``, ``"left"``/``"right"`` (that initial state is dry) or
    ``"generated"``.
    """

    g: float
    h_left: float
    u_left: float
    h_right: float
    u_right: float
    h_star: float
    dry: str

    def sample(self, x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``(h, u)`` at positions ``x`` (any shape) and time ``t > 0``; at a shock the state on its right."""
        xi = self.similarity(x, t)
        dry = (np.zeros_like(xi), xi)
        star_left = constant_fields(xi, self.h_star, self.u_star_left)
        star_right = constant_fields(xi, self.h_star, self.u_star_right)
        regions = [
            (self.left_speeds[0], dry if self.dry == "left" else constant_fields(xi, self.h_left, self.u_left)),
            (self.left_speeds[1], _fan(xi, self.h_left, self.u_left, self.g, +1.0)),
            (self.u_star_left, star_left),
            (self.u_star_right, dry),
            (self.right_speeds[0], star_right),
            (self.right_speeds[1], _fan(xi, self.h_right, self.u_right, self.g, -1.0)),
        ]
        last = dry if self.dry == "right" else constant_fields(xi, self.h_right, self.u_right)
        return select_regions(xi, regions, last)


def _fan(xi: np.ndarray, h: float, u: float, g: float, side: float) -> State:
    """The rarefaction that starts from ``(h, u)``: ``side = +1`` the left fan, ``-1`` the right one."""
    c = math.sqrt(g * h)
    celerity = np.maximum(side * (u + side * 2.0 * c - xi) / 3.0, 0.0)
    return celerity * celerity / g, (u + side * 2.0 * c + 2.0 * xi) / 3.0


def _branch(h: float, h_k: float, g: float) -> tuple[float, float]:
    """``(f_K(h), f_K'(h))`` of the module docstring (shock branch above ``h_K``, rarefaction below)."""
    if h > h_k:
        root = math.sqrt(0.5 * g * (h + h_k) / (h * h_k))
        return (h - h_k) * root, root - 0.25 * g * (h - h_k) / (h * h * root)
    c = math.sqrt(g * h)
    return 2.0 * (c - math.sqrt(g * h_k)), g / c


def _wave(h_star: float, u_star: float, h_k: float, u_k: float, g: float,
          side: float) -> tuple[str, tuple[float, float]]:
    """Kind and ``(outer, inner)`` edge speeds of the wave on one side (``+1`` left, ``-1`` right)."""
    c_k = math.sqrt(g * h_k)
    if h_star > h_k:
        speed = u_k - side * c_k * math.sqrt(0.5 * h_star * (h_star + h_k)) / h_k
        return "shock", (speed, speed)
    return "rarefaction", (u_k - side * c_k, u_star - side * math.sqrt(g * h_star))


def shallow_water_riemann(h_left: float, u_left: float, h_right: float, u_right: float, g: float = 9.81,
                          x0: float = 0.0) -> ShallowWaterRiemannSolution:
    """Solve the Riemann problem ``(h, u)_L | (h, u)_R`` at ``x0`` under gravity ``g > 0``.

    Depths must be non-negative and not both zero (a zero depth is a dry bed, module docstring).
    """
    g = check_real("g", g, low=0.0, low_open=True)
    hl, ul = check_real("h_left", h_left, low=0.0), check_real("u_left", u_left)
    hr, ur = check_real("h_right", h_right, low=0.0), check_real("u_right", u_right)
    x0 = check_real("x0", x0)
    if hl == 0.0 and hr == 0.0:
        raise InvalidArgumentError("h_left = h_right = 0: both sides are dry, there is no water to move")
    data = {"g": g, "h_left": hl, "u_left": ul, "h_right": hr, "u_right": ur, "x0": x0}
    cl, cr = math.sqrt(g * hl), math.sqrt(g * hr)
    if hl == 0.0:
        front = ur - 2.0 * cr
        return ShallowWaterRiemannSolution(**data, left_wave="none", right_wave="rarefaction",
                                           left_speeds=(front, front), right_speeds=(front, ur + cr),
                                           u_star_left=front, u_star_right=front, h_star=0.0, dry="left")
    if hr == 0.0:
        front = ul + 2.0 * cl
        return ShallowWaterRiemannSolution(**data, left_wave="rarefaction", right_wave="none",
                                           left_speeds=(ul - cl, front), right_speeds=(front, front),
                                           u_star_left=front, u_star_right=front, h_star=0.0, dry="right")
    du = ur - ul
    if 2.0 * (cl + cr) <= du:
        front_l, front_r = ul + 2.0 * cl, ur - 2.0 * cr
        return ShallowWaterRiemannSolution(**data, left_wave="rarefaction", right_wave="rarefaction",
                                           left_speeds=(ul - cl, front_l), right_speeds=(front_r, ur + cr),
                                           u_star_left=front_l, u_star_right=front_r, h_star=0.0, dry="generated")

    c_star = 0.5 * (cl + cr) - 0.25 * du  # > 0: no dry bed
    if c_star <= min(cl, cr):  # h_* <= min(h_L, h_R): two rarefactions, h_TR is exact
        h_star, u_star = c_star * c_star / g, 0.5 * (ul + ur) + cl - cr
    else:
        def star_equation(h: float) -> tuple[float, float]:
            (fl, dfl), (fr, dfr) = _branch(h, hl, g), _branch(h, hr, g)
            return fl + fr + du, dfl + dfr

        h_tr = c_star * c_star / g
        ql, qr = (math.sqrt(0.5 * g * (h_tr + h_k) / (h_tr * h_k)) for h_k in (hl, hr))
        h_ts = (ql * hl + qr * hr - du) / (ql + qr)
        h_star = increasing_root(star_equation, h_ts, min(hl, hr), h_tr)
        u_star = star_velocity(ul, _branch(h_star, hl, g)[0], ur, _branch(h_star, hr, g)[0])
    kind_l, (outer_l, inner_l) = _wave(h_star, u_star, hl, ul, g, +1.0)
    kind_r, (outer_r, inner_r) = _wave(h_star, u_star, hr, ur, g, -1.0)
    return ShallowWaterRiemannSolution(**data, left_wave=kind_l, right_wave=kind_r, left_speeds=(outer_l, inner_l),
                                       right_speeds=(inner_r, outer_r), u_star_left=u_star, u_star_right=u_star,
                                       h_star=h_star, dry="none")


def shallow_water_conserved(h: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``U = (h, h u)`` stacked on a new first axis."""
    h, u = np.asarray(h, dtype=float), np.asarray(u, dtype=float)
    return np.stack([h, h * u])


def shallow_water_flux(h: np.ndarray, u: np.ndarray, g: float) -> np.ndarray:
    """``F(U) = (h u, h u^2 + g h^2 / 2)`` stacked on a new first axis."""
    h, u = np.asarray(h, dtype=float), np.asarray(u, dtype=float)
    return np.stack([h * u, h * u * u + 0.5 * g * h * h])


def conjugate_depth_ratio(froude: float) -> float:
    """Belanger's ratio ``h_2 / h_1 = (sqrt(1 + 8 Fr^2) - 1) / 2`` of a hydraulic jump entered at ``Fr >= 1``
    (in the jump's frame)."""
    fr = check_real("froude", froude, low=1.0)
    return 0.5 * (math.sqrt(1.0 + 8.0 * fr * fr) - 1.0)


@dataclass(frozen=True)
class Bore:
    """A moving hydraulic jump: the state it runs into (``ahead``), the state it leaves (``behind``), its
    ``speed`` and the Froude number ``froude = |u_ahead - speed| / sqrt(g h_ahead)`` in its frame."""

    g: float
    h_ahead: float
    u_ahead: float
    h_behind: float
    u_behind: float
    speed: float
    froude: float
    direction: str


def bore(h_ahead: float, u_ahead: float, h_behind: float, g: float = 9.81, direction: str = "left") -> Bore:
    """The bore that raises still or moving water ``(h_ahead, u_ahead)`` to ``h_behind > h_ahead``.

    ``direction`` is where the water ahead lies: ``"left"`` (a 1-shock, a tidal bore running up a river that
    flows towards the sea on the right) or ``"right"`` (a 2-shock). From the jump conditions of the module
    docstring, ``w = u_ahead -+ sqrt(g h_behind (h_ahead + h_behind) / (2 h_ahead))`` (``-`` for ``"left"``) and
    ``u_behind = w + (u_ahead - w) h_ahead / h_behind``.
    """
    g = check_real("g", g, low=0.0, low_open=True)
    h1 = check_real("h_ahead", h_ahead, low=0.0, low_open=True)
    u1 = check_real("u_ahead", u_ahead)
    h2 = check_real("h_behind", h_behind, low=0.0, low_open=True)
    side = check_choice("direction", direction, ("left", "right"))
    if h2 <= h1:
        raise InvalidArgumentError(f"h_behind = {h2:g} must exceed h_ahead = {h1:g}: a bore raises the water level")
    relative = math.sqrt(0.5 * g * h2 * (h1 + h2) / h1)
    speed = u1 - relative if side == "left" else u1 + relative
    u2 = speed + (u1 - speed) * h1 / h2
    return Bore(g, h1, u1, h2, u2, speed, relative / math.sqrt(g * h1), side)
