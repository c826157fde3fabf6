"""Numba kernel of the near-coincidence check of :mod:`partflow.operators.assembly`: the distance from
every particle to its nearest neighbour, read off the rows of an assembled operator (no new search).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True, parallel=True)
def nearest_in_rows(positions, starts, ends, indices, lengths, periodic):
    """``nearest[i]``: the smallest distance from particle ``i`` to the particles of row ``i`` of an
    operator (entries ``starts[i] + 1 .. ends[i]``; the first entry is the diagonal), with the minimum
    image in periodic directions; ``inf`` for a row without neighbours. Coordinates lie in
    ``[lower, upper)`` (wrapped), so one shift by a period gives the minimum image."""
    n, d = positions.shape
    nearest = np.empty(n)
    x = positions[:, 0].copy()
    y = positions[:, 1].copy() if d > 1 else np.zeros(n)
    length_x = lengths[0]
    length_y = lengths[1] if d > 1 else 1.0
    half_x = 0.5 * length_x if periodic[0] else np.inf
    half_y = 0.5 * length_y if d > 1 and periodic[1] else np.inf
    for i in nb.prange(n):
        best = np.inf
        xi, yi = x[i], y[i]
        for e in range(starts[i] + 1, ends[i]):
            j = indices[e]
            dx = x[j] - xi
            dy = y[j] - yi
            if abs(dx) > half_x:
                dx -= math.copysign(length_x, dx)
            if abs(dy) > half_y:
                dy -= math.copysign(length_y, dy)
            best = min(best, dx * dx + dy * dy)
        nearest[i] = math.sqrt(best)
    return nearest
