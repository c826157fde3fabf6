"""Wall treatment of MPPM in a rectangular box.

No-slip and lid velocities enter the particle Laplacian through **wall particles**: one layer of
fixed particles on each wall at the fluid spacing ``h_p`` (plus the four corners), carrying the
wall's velocity. They are appended after the fluid particles in the operator cloud; only the
fluid rows of the assembled Laplacian are used, so for fluid particle i

    lap(u)_i = sum_{j fluid} L_ij u_j + sum_{w wall} L_iw u_w.

Wall particles also enter the face interpolation. Fluid particles are kept at least ``margin``
from every wall (a particle that crosses a wall is put back onto the line at distance ``margin``;
particles are observation points with no mass, so nothing is lost).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.mppm.impl.kernels import clip_into_box
from partflow.validation import check_integer, check_real


@dataclass(frozen=True)
class WallParticles:
    """Fixed wall particles: ``positions`` ``(m, 2)`` and prescribed ``velocities`` ``(m, 2)``."""

    positions: np.ndarray
    velocities: np.ndarray


def box_wall_particles(lower: tuple[float, float], upper: tuple[float, float], count: tuple[int, int],
                       lid_velocity: float) -> WallParticles:
    """Wall particles on the four walls of the box with ``count = (nx, ny)`` particles per wall
    (at the centres of ``nx``/``ny`` equal segments) plus the corners.

    The top wall ``y = upper[1]`` moves with ``(lid_velocity, 0)``; the corners and other walls rest.
    """
    nx = check_integer("count[0]", count[0], minimum=1)
    ny = check_integer("count[1]", count[1], minimum=1)
    lid = check_real("lid_velocity", lid_velocity)
    x = lower[0] + (np.arange(nx) + 0.5) * (upper[0] - lower[0]) / nx
    y = lower[1] + (np.arange(ny) + 0.5) * (upper[1] - lower[1]) / ny
    bottom = np.c_[x, np.full(nx, lower[1])]
    top = np.c_[x, np.full(nx, upper[1])]
    left = np.c_[np.full(ny, lower[0]), y]
    right = np.c_[np.full(ny, upper[0]), y]
    corners = np.array([[lower[0], lower[1]], [upper[0], lower[1]], [lower[0], upper[1]], [upper[0], upper[1]]])
    positions = np.concatenate([bottom, top, left, right, corners])
    velocities = np.zeros_like(positions)
    velocities[nx:2 * nx, 0] = lid
    return WallParticles(positions=positions, velocities=velocities)


def keep_inside(positions: np.ndarray, lower: tuple[float, float], upper: tuple[float, float],
                margin: float) -> np.ndarray:
    """Clip fluid ``positions`` (C-contiguous ``(n, 2)``) into ``[lower + margin, upper - margin]`` in place;
    return the moved-mask."""
    moved = np.empty(positions.shape[0], dtype=bool)
    clip_into_box(positions, lower[0] + margin, upper[0] - margin, lower[1] + margin, upper[1] - margin, moved)
    return moved
