"""The LWR traffic law (Greenshields flux, :mod:`partflow.systems.traffic`) for the finite-volume
baselines of :mod:`partflow.fv.hyperbolic1d`: UD and Van Leer with Godunov's flux of the concave ``f``,
``F(rho_L, rho_R) = min(D(rho_L), S(rho_R))`` (demand ``D(rho) = f(min(rho, rho_max/2))``, supply
``S(rho) = f(max(rho, rho_max/2))``); Van Leer reconstructs the density itself."""

from __future__ import annotations

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.fv.hyperbolic1d import ScalarFVLaw
from partflow.systems.traffic import GreenshieldsLaw


class GreenshieldsFVLaw(ScalarFVLaw):
    """:class:`~partflow.fv.hyperbolic1d.ScalarFVLaw` with the Greenshields flux and its Godunov flux."""

    def __init__(self, law: GreenshieldsLaw) -> None:
        if not isinstance(law, GreenshieldsLaw):
            raise InvalidArgumentError(f"law must be a GreenshieldsLaw, got {law!r}")
        self.law = law  # type: ignore[assignment]

    def numerical_flux(self, ul: np.ndarray, ur: np.ndarray) -> np.ndarray:
        """Godunov: ``min(D(rho_L), S(rho_R))``."""
        return self.law.godunov_flux(ul, ur)
