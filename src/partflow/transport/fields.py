"""Prescribed divergence-free velocity fields ``u(x, y)`` (Hwang's slide "Pure convection").

Each field is a :class:`VelocityField`: a kind and its parameters, evaluated by one numba formula
(:func:`partflow.transport.impl.paths.velocity`) for the particle paths and, on arrays, for any other
method that needs the same field (the finite-volume advection of :mod:`partflow.fv.advection2d`).

- :func:`uniform`: ``u = (a, b)``;
- :func:`solid_body_rotation`: ``u = -omega (y - y_c)``, ``v = omega (x - x_c)``, ``omega = 2 pi / period``
  (Zalesak's slotted disk turns about ``(0.5, 0.5)`` with period 1);
- :func:`smith_hutton`: ``u = 2 y (1 - x^2)``, ``v = -2 x (1 - y^2)``, the stream function
  ``psi = -(1 - x^2)(1 - y^2)`` of Smith & Hutton (1982) on ``[-1, 1] x [0, 1]``.

All three have ``div u = 0`` exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from partflow.transport.impl import paths
from partflow.validation import check_finite_array, check_real


@dataclass(frozen=True)
class VelocityField:
    """A prescribed steady velocity field: ``kind`` (one of the kernel's field codes) and its parameters."""

    name: str
    kind: int
    parameters: tuple[float, ...] = ()

    def params(self) -> np.ndarray:
        """The parameters as the kernels' float array (never empty)."""
        return np.array(self.parameters or (0.0,), dtype=float)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(u, v)`` at the points ``(x, y)`` (arrays of one shape)."""
        xs = check_finite_array("x", x)
        ys = check_finite_array("y", y, shape=xs.shape)
        u = np.empty(xs.size)
        v = np.empty(xs.size)
        paths.evaluate(self.kind, self.params(), np.ascontiguousarray(xs).ravel(),
                       np.ascontiguousarray(ys).ravel(), u, v)
        return u.reshape(xs.shape), v.reshape(xs.shape)


def uniform(u: float, v: float) -> VelocityField:
    """The constant field ``(u, v)``."""
    return VelocityField("uniform", paths.UNIFORM, (check_real("u", u), check_real("v", v)))


def solid_body_rotation(centre: tuple[float, float] = (0.5, 0.5), period: float = 1.0) -> VelocityField:
    """Counter-clockwise rotation about ``centre`` with ``period`` (> 0): ``omega = 2 pi / period``."""
    xc, yc = (float(c) for c in check_finite_array("centre", centre, shape=(2,)))
    omega = 2.0 * math.pi / check_real("period", period, low=0.0, low_open=True)
    return VelocityField("solid-body rotation", paths.ROTATION, (xc, yc, omega))


def smith_hutton() -> VelocityField:
    """Smith and Hutton's field ``u = 2 y (1 - x^2)``, ``v = -2 x (1 - y^2)``."""
    return VelocityField("Smith-Hutton", paths.SMITH_HUTTON)
