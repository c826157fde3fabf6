"""Exact solutions of pure convection ``phi_t + u . grad phi = 0`` in the two prescribed fields of the
seed's "Pure convection" slides, in closed form (no path integration).

*Smith-Hutton* (Smith & Hutton 1982, the limit of no diffusion): ``psi = -(1 - x^2)(1 - y^2)`` on
``[-1, 1] x [0, 1]`` is constant along the paths, the inlet ``y = 0, -1 <= x <= 0`` carries
``phi = 1 + tanh(alpha (2 x + 1))``, and the streamline through the inlet point ``x_0`` meets the outlet
``y = 0, 0 <= x <= 1`` at ``-x_0``. The steady field is therefore
``phi(x, y) = 1 + tanh(alpha (1 - 2 sqrt(1 + psi)))`` (``sqrt(1 + psi) = -x_0``), and at the outlet
``phi = 1 + tanh(alpha (1 - 2 x))``.

*Zalesak's slotted disk* (Zalesak 1979): the indicator of the disk of radius 0.15 about ``(0.5, 0.75)``
without the slot ``|x - 0.5| < 0.025, y < 0.85`` (width 0.05, length 0.25 from the disk's bottom). In the
solid-body rotation about ``(0.5, 0.5)`` the field at time ``t`` is the initial one rotated by
``omega t``; after one period it is the initial field again. :func:`smooth_bump` is a smooth hill turned the same way.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from partflow.validation import check_integer, check_real

SMITH_HUTTON_ALPHA = 10.0
DISK_CENTRE = (0.5, 0.75)
DISK_RADIUS = 0.15
SLOT_WIDTH = 0.05
SLOT_LENGTH = 0.25
BUMP_CENTRE = (0.5, 0.7)
BUMP_RADIUS = 0.25


def smith_hutton_inlet(x: np.ndarray, alpha: float = SMITH_HUTTON_ALPHA) -> np.ndarray:
    """Inlet profile ``1 + tanh(alpha (2 x + 1))`` on ``-1 <= x <= 0``."""
    return 1.0 + np.tanh(check_real("alpha", alpha, low=0.0, low_open=True) * (2.0 * np.asarray(x) + 1.0))


def smith_hutton_outlet(x: np.ndarray, alpha: float = SMITH_HUTTON_ALPHA) -> np.ndarray:
    """Outlet profile ``1 + tanh(alpha (1 - 2 x))`` on ``0 <= x <= 1``."""
    return 1.0 + np.tanh(check_real("alpha", alpha, low=0.0, low_open=True) * (1.0 - 2.0 * np.asarray(x)))


def smith_hutton_field(x: np.ndarray, y: np.ndarray, alpha: float = SMITH_HUTTON_ALPHA) -> np.ndarray:
    """The steady field ``1 + tanh(alpha (1 - 2 sqrt(1 + psi)))``, ``psi = -(1 - x^2)(1 - y^2)``."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    psi = -(1.0 - x**2) * (1.0 - y**2)
    distance = np.sqrt(np.maximum(1.0 + psi, 0.0))
    return 1.0 + np.tanh(check_real("alpha", alpha, low=0.0, low_open=True) * (1.0 - 2.0 * distance))


def smith_hutton_exit(x_inlet: np.ndarray) -> np.ndarray:
    """Where the path from the inlet point ``(x_0, 0)`` meets the outlet: ``(-x_0, 0)``."""
    return -np.asarray(x_inlet, dtype=float)


def slotted_disk(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Zalesak's slotted disk: 1 inside, 0 outside."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    disk = (x - DISK_CENTRE[0]) ** 2 + (y - DISK_CENTRE[1]) ** 2 <= DISK_RADIUS**2
    slot = (np.abs(x - DISK_CENTRE[0]) < 0.5 * SLOT_WIDTH) & (y < DISK_CENTRE[1] - DISK_RADIUS + SLOT_LENGTH)
    return (disk & ~slot).astype(float)


def smooth_bump(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A smooth hill for the rotation: ``(1 - r^2/r_0^2)^4`` for ``r < r_0 =`` :data:`BUMP_RADIUS` about
    :data:`BUMP_CENTRE`, else 0 (three continuous derivatives; its support stays inside ``r < 0.45`` of
    (0.5, 0.5), so no rotating path carries it to the boundary of the unit square)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    r2 = ((x - BUMP_CENTRE[0]) ** 2 + (y - BUMP_CENTRE[1]) ** 2) / BUMP_RADIUS**2
    return np.where(r2 < 1.0, np.clip(1.0 - r2, 0.0, None) ** 4, 0.0)


def rotated(x: np.ndarray, y: np.ndarray, angle: float, centre: tuple[float, float] = (0.5, 0.5)
            ) -> tuple[np.ndarray, np.ndarray]:
    """The points turned counter-clockwise by ``angle`` about ``centre`` (the exact solid-body path)."""
    c, s = np.cos(angle), np.sin(angle)
    dx, dy = np.asarray(x, dtype=float) - centre[0], np.asarray(y, dtype=float) - centre[1]
    return centre[0] + c * dx - s * dy, centre[1] + s * dx + c * dy


def cell_averages(function: Callable[[np.ndarray, np.ndarray], np.ndarray],
                  bounds: tuple[float, float, float, float], nx: int, ny: int, samples: int) -> np.ndarray:
    """Cell averages ``(ny, nx)`` of ``function`` on the uniform mesh of ``bounds = (x0, x1, y0, y1)``
    by the midpoint rule on ``samples x samples`` sub-cells of each cell (rows in y)."""
    nx = check_integer("nx", nx, minimum=1)
    ny = check_integer("ny", ny, minimum=1)
    samples = check_integer("samples", samples, minimum=1)
    x0, x1, y0, y1 = bounds
    xs = x0 + (np.arange(nx * samples) + 0.5) * (x1 - x0) / (nx * samples)
    out = np.empty((ny, nx))
    for j in range(ny):  # one row of cells at a time keeps the sample array small
        ys = y0 + (j * samples + np.arange(samples) + 0.5) * (y1 - y0) / (ny * samples)
        values = function(xs[None, :], ys[:, None])
        out[j] = values.reshape(samples, nx, samples).mean(axis=(0, 2))
    return out
