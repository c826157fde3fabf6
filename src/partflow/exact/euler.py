"""Exact Riemann solver of the one-dimensional Euler equations of an ideal gas, vacuum included.

Issue 18 "Gas dynamics"; the mathematics of Toro, *Riemann Solvers and Numerical Methods for Fluid
Dynamics*, 3rd ed., ch. 4. Conservation form, with ``E = p / (gamma - 1) + rho u^2 / 2`` and sound speed
``a = sqrt(gamma p / rho)``:

    U = (rho, rho u, E),    F(U) = (rho u, rho u^2 + p, u (E + p)).

The star pressure ``p_*`` (between the 1-wave and the 3-wave, on both sides of the contact) is the root of

    f(p) = f_L(p) + f_R(p) + (u_R - u_L) = 0,
    f_K(p) = (p - p_K) sqrt(A_K / (p + B_K))              for p > p_K  (shock),
    f_K(p) = 2 a_K / (gamma - 1) ((p / p_K)^z - 1)         for p <= p_K (rarefaction),

with ``A_K = 2 / ((gamma + 1) rho_K)``, ``B_K = (gamma - 1) / (gamma + 1) p_K`` and
``z = (gamma - 1) / (2 gamma)``; the contact moves at ``u_* = u_L - f_L(p_*) = u_R + f_R(p_*)``
(:func:`partflow.exact.riemann_common.star_velocity`).
The two-rarefaction pressure

    p_TR = ((a_L + a_R - (gamma - 1) (u_R - u_L) / 2) / (a_L p_L^-z + a_R p_R^-z))^(1/z)

is ``p_*`` when it is at most ``min(p_L, p_R)``; it is then computed through the star sound speeds
``a_*L = a_L (p_*/p_L)^z`` and ``a_*R``, which the Riemann invariants fix without ``p_*`` (finite where
``p_*`` underflows near vacuum). Otherwise ``p_TR`` bounds ``p_*`` from above (a shock branch lies above
the rarefaction branch continued past ``p_K``) and ``f``, increasing and concave, is solved by Newton's
iteration in ``(min(p_L, p_R), p_TR]`` from the primitive-variable guess
``p_PV = (p_L + p_R) / 2 - (u_R - u_L) (rho_L + rho_R) (a_L + a_R) / 8`` where it falls in that bracket,
else from ``p_TR`` (:func:`partflow.exact.riemann_common.increasing_root`).

Behind a left shock ``rho_*L = rho_L (p_*/p_L + mu) / (mu p_*/p_L + 1)`` with ``mu = (gamma - 1)/(gamma + 1)``,
speed ``S_L = u_L - a_L sqrt((gamma + 1)/(2 gamma) p_*/p_L + z)``; behind a left rarefaction
``rho_*L = rho_L (p_*/p_L)^(1/gamma) = rho_L (a_*L/a_L)^(2/(gamma - 1))`` with ``a_*L = a_L (p_*/p_L)^z``,
head ``u_L - a_L``, tail ``u_* - a_*L``, and inside the fan
(``xi = x/t``)

    u = 2/(gamma + 1) (a_L + (gamma - 1)/2 u_L + xi),   a = a_L (2/(gamma + 1) + mu (u_L - xi) / a_L),
    rho = rho_L (a / a_L)^(2/(gamma - 1)),               p = p_L (a / a_L)^(2 gamma/(gamma - 1)).

The right waves are the mirror images (``u -> -u``, ``a_R`` for ``a_L``).

Vacuum (``rho = p = 0``). A state with zero density and zero pressure is vacuum; its velocity is not used.
Against a vacuum on the right the left rarefaction ends at the front ``S_*L = u_L + 2 a_L/(gamma - 1)``; against
one on the left the right rarefaction ends at ``S_*R = u_R - 2 a_R/(gamma - 1)``. Two gases draw a vacuum
between them when the pressure positivity condition fails,

    du_crit = 2 a_L/(gamma - 1) + 2 a_R/(gamma - 1) <= u_R - u_L,

and the vacuum then lies between ``S_*L`` and ``S_*R``. In the vacuum ``sample`` returns ``rho = p = 0`` and
``u = x/t``, the speed of the fronts, so that ``u`` is continuous.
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
from partflow.validation import check_real


@dataclass(frozen=True)
class EulerRiemannSolution(RiemannWaves):
    """The self-similar solution of one Riemann problem; ``sample(x, t)`` returns ``(rho, u, p)``.

    The waves are described as in :class:`partflow.exact.riemann_common.RiemannWaves`; ``u_star_left`` and
    ``u_star_right`` are the contact speed without vacuum and the fronts ``S_*L``/``S_*R`` with vacuum, where
    ``p_star`` and the star densities on the vacuum side are zero. ``vacuum`` is ``"none"``,
    ``"left"``/``"right"`` (that initial state is vacuum) or ``"generated"``.
    """

    gamma: float
    rho_left: float
    u_left: float
    p_left: float
    rho_right: float
    u_right: float
    p_right: float
    p_star: float
    rho_star_left: float
    rho_star_right: float
    vacuum: str

    def sample(self, x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(rho, u, p)`` at positions ``x`` (any shape) and time ``t > 0``.

        At a discontinuity ``x = x0 + s t`` the state on its right is returned.
        """
        xi = self.similarity(x, t)
        g = self.gamma
        left_fan = _fan(xi, self.rho_left, self.u_left, self.p_left, g, +1.0)
        right_fan = _fan(xi, self.rho_right, self.u_right, self.p_right, g, -1.0)
        vacuum = (np.zeros_like(xi), xi, np.zeros_like(xi))
        regions = [  # (upper edge in xi, state), from left to right; the last one has no upper edge
            (self.left_speeds[0], constant_fields(xi, self.rho_left, self.u_left, self.p_left)),
            (self.left_speeds[1], left_fan),
            (self.u_star_left, constant_fields(xi, self.rho_star_left, self.u_star_left, self.p_star)),
            (self.u_star_right, vacuum),
            (self.right_speeds[0], constant_fields(xi, self.rho_star_right, self.u_star_right, self.p_star)),
            (self.right_speeds[1], right_fan),
        ]
        if self.vacuum == "left":
            regions[0] = (regions[0][0], vacuum)
        last = vacuum if self.vacuum == "right" else constant_fields(xi, self.rho_right, self.u_right, self.p_right)
        return select_regions(xi, regions, last)


def _fan(xi: np.ndarray, rho: float, u: float, p: float, gamma: float, side: float) -> State:
    """The rarefaction fan that starts from ``(rho, u, p)``: ``side = +1`` the left fan, ``-1`` the right."""
    if rho == 0.0:
        zero = np.zeros_like(xi)
        return zero, xi, zero
    a = math.sqrt(gamma * p / rho)
    mu = (gamma - 1.0) / (gamma + 1.0)
    ratio = np.maximum(2.0 / (gamma + 1.0) + side * mu * (u - xi) / a, 0.0)
    velocity = 2.0 / (gamma + 1.0) * (side * a + 0.5 * (gamma - 1.0) * u + xi)
    return rho * ratio ** (2.0 / (gamma - 1.0)), velocity, p * ratio ** (2.0 * gamma / (gamma - 1.0))


def _branch(p: float, rho_k: float, p_k: float, gamma: float) -> tuple[float, float]:
    """``(f_K(p), f_K'(p))`` of the module docstring (shock branch above ``p_K``, rarefaction below)."""
    a_k = math.sqrt(gamma * p_k / rho_k)
    if p > p_k:
        a_coef = 2.0 / ((gamma + 1.0) * rho_k)
        b_coef = (gamma - 1.0) / (gamma + 1.0) * p_k
        root = math.sqrt(a_coef / (p + b_coef))
        return (p - p_k) * root, root * (1.0 - 0.5 * (p - p_k) / (p + b_coef))
    z = 0.5 * (gamma - 1.0) / gamma
    log_ratio = math.log(p / p_k)
    value = 2.0 * a_k / (gamma - 1.0) * math.expm1(z * log_ratio)
    return value, math.exp(-(z + 1.0 / gamma) * log_ratio) / (rho_k * a_k)


def _star_side(p_star: float, u_star: float, rho_k: float, u_k: float, p_k: float, gamma: float, side: float,
               a_star: float | None = None) -> tuple[float, str, tuple[float, float]]:
    """Star density, wave kind and ``(outer, inner)`` edge speeds of the wave on one side (``+1`` left).

    ``a_star``, the star sound speed of a rarefaction, is ``a_K (p_*/p_K)^z`` unless given (the
    two-rarefaction case gives it, finite where ``p_*`` underflows)."""
    a_k = math.sqrt(gamma * p_k / rho_k)
    if p_star > p_k:
        ratio = p_star / p_k
        mu = (gamma - 1.0) / (gamma + 1.0)
        speed = u_k - side * a_k * math.sqrt(0.5 * (gamma + 1.0) / gamma * ratio + 0.5 * (gamma - 1.0) / gamma)
        return rho_k * (ratio + mu) / (mu * ratio + 1.0), "shock", (speed, speed)
    if a_star is None:
        a_star = a_k * (p_star / p_k) ** (0.5 * (gamma - 1.0) / gamma)
    rho_star = rho_k * (a_star / a_k) ** (2.0 / (gamma - 1.0))
    return rho_star, "rarefaction", (u_k - side * a_k, u_star - side * a_star)


def _state(side: str, rho: object, u: object, p: object) -> tuple[float, float, float]:
    rho_v = check_real(f"rho_{side}", rho, low=0.0)
    u_v = check_real(f"u_{side}", u)
    p_v = check_real(f"p_{side}", p, low=0.0)
    if (rho_v == 0.0) != (p_v == 0.0):
        zero, other = ("rho", "p") if rho_v == 0.0 else ("p", "rho")
        raise InvalidArgumentError(f"{zero}_{side} = 0 with {other}_{side} = {max(rho_v, p_v):g}: only vacuum "
                                   f"(rho_{side} = p_{side} = 0) may have a zero density or pressure")
    return rho_v, u_v, p_v


def euler_riemann(rho_left: float, u_left: float, p_left: float, rho_right: float, u_right: float,
                  p_right: float, gamma: float = 1.4, x0: float = 0.0) -> EulerRiemannSolution:
    """Solve the Riemann problem ``(rho, u, p)_L | (rho, u, p)_R`` at ``x0`` for an ideal gas of ``gamma > 1``.

    Densities and pressures must be positive, or both zero on one side (vacuum, module docstring).
    """
    g = check_real("gamma", gamma, low=1.0, low_open=True)
    rl, ul, pl = _state("left", rho_left, u_left, p_left)
    rr, ur, pr = _state("right", rho_right, u_right, p_right)
    x0 = check_real("x0", x0)
    if rl == 0.0 and rr == 0.0:
        raise InvalidArgumentError("rho_left = rho_right = 0: both states are vacuum, there is no gas to move")
    data = {"gamma": g, "rho_left": rl, "u_left": ul, "p_left": pl, "rho_right": rr, "u_right": ur, "p_right": pr,
            "x0": x0}
    if rl == 0.0:
        front = ur - 2.0 * math.sqrt(g * pr / rr) / (g - 1.0)
        return EulerRiemannSolution(**data, left_wave="none", right_wave="rarefaction", left_speeds=(front, front),
                                    right_speeds=(front, ur + math.sqrt(g * pr / rr)), u_star_left=front,
                                    u_star_right=front, p_star=0.0, rho_star_left=0.0, rho_star_right=0.0,
                                    vacuum="left")
    if rr == 0.0:
        front = ul + 2.0 * math.sqrt(g * pl / rl) / (g - 1.0)
        return EulerRiemannSolution(**data, left_wave="rarefaction", right_wave="none",
                                    left_speeds=(ul - math.sqrt(g * pl / rl), front), right_speeds=(front, front),
                                    u_star_left=front, u_star_right=front, p_star=0.0, rho_star_left=0.0,
                                    rho_star_right=0.0, vacuum="right")
    al, ar = math.sqrt(g * pl / rl), math.sqrt(g * pr / rr)
    du = ur - ul
    if 2.0 * (al + ar) / (g - 1.0) <= du:
        front_l, front_r = ul + 2.0 * al / (g - 1.0), ur - 2.0 * ar / (g - 1.0)
        return EulerRiemannSolution(**data, left_wave="rarefaction", right_wave="rarefaction",
                                    left_speeds=(ul - al, front_l), right_speeds=(front_r, ur + ar),
                                    u_star_left=front_l, u_star_right=front_r, p_star=0.0, rho_star_left=0.0,
                                    rho_star_right=0.0, vacuum="generated")

    z = 0.5 * (g - 1.0) / g
    p_ratio = (pl / pr) ** z
    drive = al + ar - 0.5 * (g - 1.0) * du  # > 0: no vacuum
    a_star_l, a_star_r = al * drive / (al + ar * p_ratio), ar * p_ratio * drive / (al + ar * p_ratio)
    if a_star_l <= al and a_star_r <= ar:  # p_* <= min(p_L, p_R): two rarefactions, p_TR is exact
        u_star = 0.5 * (ul + ur) + (a_star_r - ar - a_star_l + al) / (g - 1.0)
        p_star = pl * (a_star_l / al) ** (1.0 / z)
        rho_l, kind_l, (outer_l, inner_l) = _star_side(p_star, u_star, rl, ul, pl, g, +1.0, a_star_l)
        rho_r, kind_r, (outer_r, inner_r) = _star_side(p_star, u_star, rr, ur, pr, g, -1.0, a_star_r)
    else:
        def star_equation(p: float) -> tuple[float, float]:
            (fl, dfl), (fr, dfr) = _branch(p, rl, pl, g), _branch(p, rr, pr, g)
            return fl + fr + du, dfl + dfr

        p_tr = pl * (a_star_l / al) ** (1.0 / z)
        p_pv = 0.5 * (pl + pr) - 0.125 * du * (rl + rr) * (al + ar)
        p_star = increasing_root(star_equation, p_pv, min(pl, pr), p_tr)
        u_star = star_velocity(ul, _branch(p_star, rl, pl, g)[0], ur, _branch(p_star, rr, pr, g)[0])
        rho_l, kind_l, (outer_l, inner_l) = _star_side(p_star, u_star, rl, ul, pl, g, +1.0)
        rho_r, kind_r, (outer_r, inner_r) = _star_side(p_star, u_star, rr, ur, pr, g, -1.0)
    return EulerRiemannSolution(**data, left_wave=kind_l, right_wave=kind_r, left_speeds=(outer_l, inner_l),
                                right_speeds=(inner_r, outer_r), u_star_left=u_star, u_star_right=u_star,
                                p_star=p_star, rho_star_left=rho_l, rho_star_right=rho_r, vacuum="none")


def euler_conserved(rho: np.ndarray, u: np.ndarray, p: np.ndarray, gamma: float) -> np.ndarray:
    """``U = (rho, rho u, E)`` stacked on a new first axis, ``E = p/(gamma - 1) + rho u^2/2``."""
    rho, u, p = (np.asarray(v, dtype=float) for v in (rho, u, p))
    return np.stack([rho, rho * u, p / (gamma - 1.0) + 0.5 * rho * u * u])


def euler_flux(rho: np.ndarray, u: np.ndarray, p: np.ndarray, gamma: float) -> np.ndarray:
    """``F(U) = (rho u, rho u^2 + p, u (E + p))`` stacked on a new first axis."""
    rho, u, p = (np.asarray(v, dtype=float) for v in (rho, u, p))
    energy = p / (gamma - 1.0) + 0.5 * rho * u * u
    return np.stack([rho * u, rho * u * u + p, u * (energy + p)])
