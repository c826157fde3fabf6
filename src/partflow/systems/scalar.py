"""Scalar conservation laws ``u_t + f(u)_x = 0`` (Hwang's slides "Linear Problem" and "Burger's Equation
(1)-(2)"): the flux ``f`` and the characteristic speed ``f'(u)``, shared by the CPM and the finite-volume
schemes (neither imports the other)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.validation import check_choice, check_real

LAW_CODES = {"linear": 0, "burgers": 1}


@dataclass(frozen=True)
class ScalarLaw:
    """A scalar law: ``"linear"`` (``f = a u``) or ``"burgers"`` (``f = u^2/2``)."""

    name: str
    speed: float = 0.0

    def __post_init__(self) -> None:
        check_choice("law", self.name, tuple(LAW_CODES))
        check_real("speed", self.speed)

    @property
    def code(self) -> int:
        return LAW_CODES[self.name]

    def flux(self, u: np.ndarray) -> np.ndarray:
        """``f(u)``."""
        return self.speed * u if self.name == "linear" else 0.5 * u * u

    def characteristic_speed(self, u: np.ndarray) -> np.ndarray:
        """``f'(u)``."""
        return np.full_like(u, self.speed) if self.name == "linear" else np.asarray(u, dtype=float)


BURGERS = ScalarLaw("burgers")


def linear_advection(speed: float) -> ScalarLaw:
    """The law ``u_t + a u_x = 0`` with ``a = speed``."""
    return ScalarLaw("linear", speed)
