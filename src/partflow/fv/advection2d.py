"""Second-order upwind finite-volume advection of a scalar in a prescribed 2-D velocity field: the
Eulerian comparison of the seed's "Pure convection" slides (the convection-term error the particles avoid).

``phi_t + div(u phi) = 0`` on ``nx x ny`` uniform cells of ``[x0, x1] x [y0, y1]`` (cell averages, rows in
y). MUSCL: in each cell the slopes in x and y are limited (van Leer ``s = (a b + |a b|)/(a + b)`` or
minmod, ``a, b`` the one-sided differences; ``none`` takes the central slope ``(a + b)/2``, Fromm's
scheme), the face value on the upwind side is ``phi_i +- s_i/2`` and
the flux is ``F = u_f phi_upwind`` with ``u_f`` the prescribed normal velocity at the face centre (the
face average for fields linear along the face, as all of :mod:`partflow.transport.fields` are). Time
advances with the two-stage SSP Runge-Kutta (Heun) method, ``dt = C / max(|u|/dx + |v|/dy)`` shortened so
that a whole number of steps ends at ``t_end``.

Boundaries (not periodic): a boundary face with ``u . n < 0`` takes the inflow value ``inflow(x, y)`` at
its centre; an outflow face takes the interior reconstruction. The slopes of the boundary cells use a
ghost cell from linear extrapolation of the interior, or ``2 phi_b - phi_0`` behind an inflow face, so the
scheme stays second order up to the boundary. ``periodic=True`` wraps both directions.
This module shares nothing with the particle transport but the velocity function.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError, SimulationBlowUpError
from partflow.validation import check_choice, check_finite_array, check_integer, check_real

Velocity = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
Scalar = Callable[[np.ndarray, np.ndarray], np.ndarray]
LIMITERS = ("van_leer", "minmod", "none")


def _limited(a: np.ndarray, b: np.ndarray, limiter: str) -> np.ndarray:
    if limiter == "none":  # Fromm's scheme: the central slope, linear and second order, not TVD
        return 0.5 * (a + b)
    if limiter == "minmod":
        return np.where(a * b > 0.0, np.sign(a) * np.minimum(np.abs(a), np.abs(b)), 0.0)
    product = a * b
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(product > 0.0, 2.0 * product / (a + b), 0.0)


@dataclass(frozen=True)
class AdvectionRun:
    """The cell averages at ``t_end``, the step used and the number of steps."""

    phi: np.ndarray
    dt: float
    steps: int


class MUSCLAdvection:
    """The scheme of the module docstring on one mesh; face velocities are evaluated once."""

    def __init__(self, velocity: Velocity, bounds: tuple[float, float, float, float], nx: int, ny: int, *,
                 inflow: Scalar | None = None, periodic: bool = False, limiter: str = "van_leer") -> None:
        x0, x1, y0, y1 = (float(v) for v in check_finite_array("bounds", bounds, shape=(4,)))
        if not (x0 < x1 and y0 < y1):
            raise InvalidArgumentError(f"bounds = {tuple(bounds)} must have x0 < x1 and y0 < y1")
        self.nx = check_integer("nx", nx, minimum=2)
        self.ny = check_integer("ny", ny, minimum=2)
        self.limiter = check_choice("limiter", limiter, LIMITERS)
        self.periodic = bool(periodic)
        if not self.periodic and inflow is None:
            raise InvalidArgumentError("inflow must be given (a function of x, y) unless periodic=True")
        self.bounds = (x0, x1, y0, y1)
        self.dx, self.dy = (x1 - x0) / self.nx, (y1 - y0) / self.ny
        xc = x0 + (np.arange(self.nx) + 0.5) * self.dx
        yc = y0 + (np.arange(self.ny) + 0.5) * self.dy
        self.x_centres, self.y_centres = xc, yc
        xf = x0 + np.arange(self.nx + 1) * self.dx
        yf = y0 + np.arange(self.ny + 1) * self.dy
        xx, yy = np.meshgrid(xf, yc)  # x-faces: (ny, nx + 1)
        self.u_face = np.asarray(velocity(xx, yy)[0], dtype=float)
        xx, yy = np.meshgrid(xc, yf)  # y-faces: (ny + 1, nx)
        self.v_face = np.asarray(velocity(xx, yy)[1], dtype=float)
        if self.periodic:
            self.left_in = self.right_in = self.bottom_in = self.top_in = None
        else:
            self.left_in = np.asarray(inflow(np.full(self.ny, x0), yc), dtype=float)
            self.right_in = np.asarray(inflow(np.full(self.ny, x1), yc), dtype=float)
            self.bottom_in = np.asarray(inflow(xc, np.full(self.nx, y0)), dtype=float)
            self.top_in = np.asarray(inflow(xc, np.full(self.nx, y1)), dtype=float)
        rate = np.abs(0.5 * (self.u_face[:, :-1] + self.u_face[:, 1:])) / self.dx \
            + np.abs(0.5 * (self.v_face[:-1, :] + self.v_face[1:, :])) / self.dy
        face_rate = max(np.abs(self.u_face).max() / self.dx, np.abs(self.v_face).max() / self.dy)
        self.max_rate = float(max(rate.max(), face_rate))
        if self.max_rate == 0.0:
            raise InvalidArgumentError("the velocity is zero on every face: nothing is advected")

    def time_step(self, courant: float, t_end: float) -> tuple[float, int]:
        """``dt <= courant / max(|u|/dx + |v|/dy)`` with a whole number of steps to ``t_end``."""
        check_real("courant", courant, low=0.0, high=1.0, low_open=True)
        t_end = check_real("t_end", t_end, low=0.0, low_open=True)
        steps = int(np.ceil(t_end * self.max_rate / courant))
        return t_end / steps, steps

    def _faces(self, phi: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
        """Left/right (lower/upper) states at the faces normal to ``axis`` (1: x-faces, 0: y-faces)."""
        p = np.moveaxis(phi, axis, 0)
        if self.periodic:
            ghost_low, ghost_high = p[-1:], p[:1]
        else:
            velocity = self.u_face if axis == 1 else self.v_face
            normal = np.moveaxis(velocity, axis, 0)
            low_in, high_in = (self.left_in, self.right_in) if axis == 1 else (self.bottom_in, self.top_in)
            ghost_low = np.where(normal[0] > 0.0, 2.0 * low_in - p[0], 2.0 * p[0] - p[1])[None]
            ghost_high = np.where(normal[-1] < 0.0, 2.0 * high_in - p[-1], 2.0 * p[-1] - p[-2])[None]
        padded = np.concatenate([ghost_low, p, ghost_high])
        difference = np.diff(padded, axis=0)
        slope = _limited(difference[:-1], difference[1:], self.limiter)
        plus, minus = p + 0.5 * slope, p - 0.5 * slope  # values at the high and the low face of each cell
        if self.periodic:
            left = np.concatenate([plus[-1:], plus])
            right = np.concatenate([minus, minus[:1]])
        else:
            left = np.concatenate([low_in[None], plus])
            right = np.concatenate([minus, high_in[None]])
        return np.moveaxis(left, 0, axis), np.moveaxis(right, 0, axis)

    def boundary_face_values(self, phi: np.ndarray, side: str) -> np.ndarray:
        """The upwind value at each face of ``side`` ('left', 'right', 'bottom', 'top'): what leaves or enters."""
        check_choice("side", side, ("left", "right", "bottom", "top"))
        axis = 1 if side in ("left", "right") else 0
        left, right = self._faces(phi, axis)
        velocity = self.u_face if axis == 1 else self.v_face
        upwind = np.where(velocity > 0.0, left, right)
        index = 0 if side in ("left", "bottom") else -1
        return upwind[:, index] if axis == 1 else upwind[index, :]

    def rate(self, phi: np.ndarray) -> np.ndarray:
        """``-div(u phi)`` of the cell averages ``phi``."""
        left, right = self._faces(phi, 1)
        flux_x = self.u_face * np.where(self.u_face > 0.0, left, right)
        lower, upper = self._faces(phi, 0)
        flux_y = self.v_face * np.where(self.v_face > 0.0, lower, upper)
        return -(np.diff(flux_x, axis=1) / self.dx + np.diff(flux_y, axis=0) / self.dy)

    def run(self, phi0: np.ndarray, t_end: float, courant: float = 0.4) -> AdvectionRun:
        """Advance the cell averages ``phi0`` (shape ``(ny, nx)``) to ``t_end`` with SSP-RK2."""
        phi = check_finite_array("phi0", phi0, shape=(self.ny, self.nx)).copy()
        dt, steps = self.time_step(courant, t_end)
        for step in range(steps):
            stage = phi + dt * self.rate(phi)
            phi = 0.5 * (phi + stage + dt * self.rate(stage))
            if not np.isfinite(phi).all():
                raise SimulationBlowUpError(f"MUSCL advection: non-finite values at step {step + 1} of {steps}",
                                             step=step + 1, time=(step + 1) * dt)
        return AdvectionRun(phi, dt, steps)
