"""Time integrators of the particle paths ``dx/dt = u(x)``: explicit Runge-Kutta methods, each a strategy
given by its Butcher tableau and passed to the transport (:class:`partflow.transport.ParticleTransport`).

- ``euler``: explicit Euler, order 1, ``x^{n+1} = x^n + dt u(x^n)``;
- ``heun``: Heun's RK2, order 2, ``k1 = u(x^n)``, ``k2 = u(x^n + dt k1)``, ``x^{n+1} = x^n + dt (k1 + k2)/2``;
- ``rk4``: the classical fourth-order Runge-Kutta method.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.validation import check_choice


@dataclass(frozen=True)
class Integrator:
    """An explicit Runge-Kutta method: ``a`` (strictly lower triangular, one row per stage), weights ``b``."""

    name: str
    order: int
    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]

    def tableau(self) -> tuple[np.ndarray, np.ndarray]:
        """``(a, b)`` as the kernels' float arrays."""
        return np.array(self.a, dtype=float).reshape(len(self.b), len(self.b)), np.array(self.b, dtype=float)


EULER = Integrator("euler", 1, ((0.0,),), (1.0,))
HEUN = Integrator("heun", 2, ((0.0, 0.0), (1.0, 0.0)), (0.5, 0.5))
RK4 = Integrator("rk4", 4, ((0.0, 0.0, 0.0, 0.0), (0.5, 0.0, 0.0, 0.0), (0.0, 0.5, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0)),
                 (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0))
INTEGRATORS: dict[str, Integrator] = {i.name: i for i in (EULER, HEUN, RK4)}


def integrator(name: str) -> Integrator:
    """The integrator called ``name`` (one of :data:`INTEGRATORS`)."""
    return INTEGRATORS[check_choice("integrator", name, tuple(INTEGRATORS))]
