"""The LWR traffic model with the Greenshields flux (Hwang's slide "Traffic flow (LWR model)").

Lighthill-Whitham-Richards: the density ``rho(x, t)`` of vehicles obeys

    rho_t + f(rho)_x = 0,   f(rho) = u_max rho (1 - rho/rho_max),   0 <= rho <= rho_max,

(velocity ``v = u_max (1 - rho/rho_max)``, flux ``f = rho v``). Its characteristic speed

    w = f'(rho) = u_max (1 - 2 rho/rho_max)

is affine in ``rho``, so ``rho = rho_max (u_max - w)/(2 u_max)`` and

    f(rho) = rho_max (u_max^2 - w^2)/(4 u_max),
    rho_t + f(rho)_x = -(rho_max/(2 u_max)) [w_t + (w^2/2)_x].

The LWR law is thus a constant multiple of Burgers' law for ``w``: every weak solution of one is a
weak solution of the other. Their shocks coincide: the Rankine-Hugoniot speed of a density jump,
``s = (f(rho_L) - f(rho_R))/(rho_L - rho_R) = u_max (1 - (rho_L + rho_R)/rho_max)``, equals the Burgers
shock speed ``(w_L + w_R)/2`` of the mapped states; Lax's condition ``f'(rho_L) > s > f'(rho_R)`` is
``w_L > s > w_R``, so a jump up in density (a queue ahead) is a shock and a jump down is a fan; and an
entropy pair ``(eta(w), q(w))`` of Burgers is one of LWR after the affine change of variable (``eta``
stays convex), so the entropy solutions are the same. The CPM of LWR is therefore the Burgers CPM on
``w`` (no kernel of its own), mapped back; vehicle counts follow from
``int rho dx = rho_max (u_max (b - a) - int_a^b w dx)/(2 u_max)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.validation import check_finite_array, check_real


@dataclass(frozen=True)
class GreenshieldsLaw:
    """``f(rho) = u_max rho (1 - rho/rho_max)`` with ``u_max > 0`` (free-flow speed) and ``rho_max > 0``
    (jam density)."""

    u_max: float = 1.0
    rho_max: float = 1.0

    def __post_init__(self) -> None:
        check_real("u_max", self.u_max, low=0.0, low_open=True)
        check_real("rho_max", self.rho_max, low=0.0, low_open=True)

    @property
    def critical_density(self) -> float:
        """``rho_max/2``, where the flux is largest (capacity ``u_max rho_max/4``)."""
        return 0.5 * self.rho_max

    def check_density(self, name: str, rho: object) -> np.ndarray:
        """``rho`` as a finite array inside ``[0, rho_max]``, or an error naming ``name``, the value and the range."""
        values = np.atleast_1d(check_finite_array(name, rho))
        outside = (values < 0.0) | (values > self.rho_max)
        if np.any(outside):
            bad = float(values[np.flatnonzero(outside)[0]])
            raise InvalidArgumentError(f"{name} = {bad:g} is outside the allowed range [0, rho_max = {self.rho_max:g}]")
        return values

    def flux(self, rho: np.ndarray) -> np.ndarray:
        """``f(rho) = u_max rho (1 - rho/rho_max)``."""
        return self.u_max * rho * (1.0 - rho / self.rho_max)

    def characteristic_speed(self, rho: np.ndarray) -> np.ndarray:
        """``f'(rho) = u_max (1 - 2 rho/rho_max)``: the Burgers variable ``w``."""
        return self.u_max * (1.0 - 2.0 * np.asarray(rho, dtype=float) / self.rho_max)

    def density_from_speed(self, w: np.ndarray) -> np.ndarray:
        """The inverse map ``rho = rho_max (u_max - w)/(2 u_max)``."""
        return self.rho_max * (self.u_max - np.asarray(w, dtype=float)) / (2.0 * self.u_max)

    def shock_speed(self, rho_left: float, rho_right: float) -> float:
        """Rankine-Hugoniot ``s = (f(rho_L) - f(rho_R))/(rho_L - rho_R)`` (``f'(rho)`` for equal states)."""
        left = check_real("rho_left", rho_left)
        right = check_real("rho_right", rho_right)
        if left == right:
            return float(self.characteristic_speed(np.array([left]))[0])
        fl, fr = self.flux(np.array([left, right]))
        return float((fl - fr) / (left - right))

    def godunov_flux(self, rho_left: np.ndarray, rho_right: np.ndarray) -> np.ndarray:
        """Godunov's flux of the concave ``f``: ``min(D(rho_L), S(rho_R))`` with the demand
        ``D(rho) = f(min(rho, rho_c))`` and the supply ``S(rho) = f(max(rho, rho_c))``, ``rho_c = rho_max/2``."""
        rho_c = self.critical_density
        return np.minimum(self.flux(np.minimum(rho_left, rho_c)), self.flux(np.maximum(rho_right, rho_c)))
