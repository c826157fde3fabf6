"""Numba kernel of the near-coincidence check of :mod:`partflow.operators.assembly`: the distance from
every particle to its nearest neighbour, read off the rows of an assembled operator (no new search).
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, parallel=True)
def nearest_in_rows(positions, starts, ends, indices, lengths, periodic):
    """``nearest[i]``: the smallest distance from particle ``i`` to the particles of row ``i`` of an
    operator (entries ``starts[i] + 1 .. ends[i]``; the first entry is the diagonal), with the minimum
    image in periodic directions; ``inf`` for a row without neighbours."""
    n, d = positions.shape
    nearest = np.empty(n)
    for i in nb.prange(n):
        best = np.inf
        for e in range(starts[i] + 1, ends[i]):
            j = indices[e]
            r2 = 0.0
            for k in range(d):
                dx = positions[j, k] - positions[i, k]
                if periodic[k]:
                    dx -= lengths[k] * np.round(dx / lengths[k])
                r2 += dx * dx
            best = min(best, r2)
        nearest[i] = np.sqrt(best)
    return nearest
