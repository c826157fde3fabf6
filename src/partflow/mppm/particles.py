"""Seeding and management of the MPPM velocity particles.

Particles are observation points that carry velocity but no mass (Hwang's slides "Essentials of
present proposition": "particle as observation point", "no particle management constraint"),
so particles may be added and removed freely. :func:`manage_particles` keeps the cloud usable
for the Laplacians, whose terms grow like ``1/r^2`` for close pairs:

1. **close pairs**: of two fluid particles closer than ``min_distance`` the later one is removed;
2. **crowded cells**: in the lattice of cells of side ``spacing``, particles beyond
   ``max_per_cell`` in a cell are removed;
3. **holes**: every empty lattice cell gets a particle at its centre whose velocity is
   interpolated from the remaining particles (wall particles included) by the caller's ``sample``
   (the solver passes the quadratic least-squares interpolation, ``Settings.refill_interpolation``).

Everything is deterministic (no random numbers), so a resumed run repeats an uninterrupted one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from partflow.mppm.impl.kernels import bin_particles, later_of_close_pairs, thin_crowded_cells
from partflow.mppm.interpolation import cell_grid
from partflow.validation import check_integer, check_real


def seed_lattice(lower: tuple[float, float], upper: tuple[float, float], counts: tuple[int, int],
                 jitter: float = 0.0, seed: int = 0) -> np.ndarray:
    """``counts[0] x counts[1]`` particles at cell centres, each moved by ``jitter * h * (xi - 1/2)``
    with ``xi`` uniform in [0, 1) from ``numpy.random.default_rng(seed)`` (jitter in [0, 1))."""
    nx = check_integer("counts[0]", counts[0], minimum=1)
    ny = check_integer("counts[1]", counts[1], minimum=1)
    alpha = check_real("jitter", jitter, low=0.0, high=1.0, high_open=True)
    check_integer("seed", seed, minimum=0)
    hx = (upper[0] - lower[0]) / nx
    hy = (upper[1] - lower[1]) / ny
    gx, gy = np.meshgrid(lower[0] + (np.arange(nx) + 0.5) * hx, lower[1] + (np.arange(ny) + 0.5) * hy,
                         indexing="ij")
    positions = np.c_[gx.ravel(), gy.ravel()]
    if alpha > 0.0:
        shift = np.random.default_rng(seed).random(positions.shape) - 0.5
        positions += alpha * shift * np.array([hx, hy])
    return positions


@dataclass(frozen=True)
class ManagementCounts:
    """Particles removed as close pairs, removed from crowded cells, and added into holes."""

    close_pairs: int
    crowded: int
    added: int


def manage_particles(positions: np.ndarray, velocities: np.ndarray, lower: tuple[float, float],
                     upper: tuple[float, float], spacing: float, min_distance: float, max_per_cell: int,
                     sample: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray], *,
                     fillable: Callable[[np.ndarray], np.ndarray] | None = None
                     ) -> tuple[np.ndarray, np.ndarray, ManagementCounts]:
    """Apply the three rules of the module docstring; return new positions, velocities and counts.

    ``sample(points, positions, velocities)`` interpolates the velocity at ``points`` from the kept
    fluid particles (the caller adds the wall particles). ``fillable(centres)`` (bool per centre)
    restricts rule 3 to the cells of the fluid region (a solid step, for instance); default: all.
    """
    h = check_real("spacing", spacing, low=0.0, low_open=True)
    d_min = check_real("min_distance", min_distance, low=0.0, high=h, low_open=True)
    check_integer("max_per_cell", max_per_cell, minimum=1)
    low, cell_size, ncx_list, ncy_list = cell_grid(lower, upper, h)
    order, start = bin_particles(positions, low, cell_size, ncx_list, ncy_list)
    close = np.empty(positions.shape[0], dtype=np.bool_)
    later_of_close_pairs(positions, d_min, low, cell_size, ncx_list, ncy_list, order, start, close)
    keep = ~close
    close_pairs = int(close.sum())
    ncx = max(1, round((upper[0] - lower[0]) / spacing))
    ncy = max(1, round((upper[1] - lower[1]) / spacing))
    crowded, empty = thin_crowded_cells(positions, keep, np.asarray(lower, dtype=float),
                                        np.asarray(upper, dtype=float), ncx, ncy, max_per_cell)
    centres = np.c_[lower[0] + (empty // ncy + 0.5) * (upper[0] - lower[0]) / ncx,
                    lower[1] + (empty % ncy + 0.5) * (upper[1] - lower[1]) / ncy]
    if fillable is not None and empty.size:
        allowed = np.asarray(fillable(centres), dtype=bool)
        empty, centres = empty[allowed], centres[allowed]
    new_positions = np.compress(keep, positions, axis=0)  # rows by mask: np.compress is ~8x faster than [keep]
    new_velocities = np.compress(keep, velocities, axis=0)
    if empty.size:
        added = sample(centres, new_positions, new_velocities)
        new_positions = np.concatenate([new_positions, centres])
        new_velocities = np.concatenate([new_velocities, added])
    return new_positions, new_velocities, ManagementCounts(close_pairs=close_pairs, crowded=crowded,
                                                           added=int(empty.size))
