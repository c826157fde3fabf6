"""Numba kernels of MPPM: weighted particle-to-point interpolation and the bilinear pressure gradient.

Interpolation (seed slide "Pressure equation", facial velocity interpolation):

    f(x) = sum_p f_p w(|x_p - x|, re) / sum_p w(|x_p - x|, re),   w(r, re) = re/r - 1 (r < re).

``w`` is singular at r = 0; distances are floored at ``1e-9 re`` so a particle sitting on the
point dominates instead of dividing by zero. Each point scans the particles of the neighbour-search
cell list (:func:`partflow.operators.impl.neighbour_kernels.candidate_ranges`); the close-pair test
of particle management uses a plain cell list of side ``>=`` the minimum distance.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from partflow.operators.impl.neighbour_kernels import (
    CHUNK,
    candidate_ranges,
    counting_sort_by_cell,
    range_capacity,
    reach_of,
)


@nb.njit(cache=True, inline="always")
def _cell_of(x, y, lower, cell_size, ncx, ncy):
    cx = min(max(int((x - lower[0]) / cell_size), 0), ncx - 1)
    cy = min(max(int((y - lower[1]) / cell_size), 0), ncy - 1)
    return cx, cy


@nb.njit(cache=True)
def bin_particles(positions, lower, cell_size, ncx, ncy):
    """Counting sort of particles into an ``ncx x ncy`` grid of cells of side ``cell_size``."""
    n = positions.shape[0]
    cell = np.empty(n, dtype=np.int64)
    for p in range(n):
        cx, cy = _cell_of(positions[p, 0], positions[p, 1], lower, cell_size, ncx, ncy)
        cell[p] = cx * ncy + cy
    return counting_sort_by_cell(cell, ncx * ncy)


@nb.njit(cache=True, error_model="numpy", fastmath={"reassoc"})
def _slice_sums(sorted_positions, values, first, end, ox, oy, re, floor):
    """``(sum w, sum w u, sum w v)`` over the sorted particles ``first:end`` at offset ``(ox, oy)``
    from the point (a loop without stores, so its sums run in SIMD lanes reproducibly)."""
    wsum = 0.0
    acc0 = 0.0
    acc1 = 0.0
    for s in range(first, end):
        dx = sorted_positions[s, 0] + ox
        dy = sorted_positions[s, 1] + oy
        dist = np.sqrt(dx * dx + dy * dy)
        w = re / max(dist, floor) - 1.0 if dist < re else 0.0
        wsum += w
        acc0 += w * values[s, 0]
        acc1 += w * values[s, 1]
    return wsum, acc0, acc1


@nb.njit(cache=True, parallel=True)
def weighted_interpolation(points, values, re, cells, out):
    """``out[m] = sum_p values[p] w_pm / sum_p w_pm`` over the particles within re of ``points[m]``
    (NaN if there is none). ``cells`` is the cell list of the particles and ``values`` (two
    components) is in its sorted order."""
    floor = 1e-9 * re
    reach = reach_of(re, cells)
    sorted_positions = cells.sorted_positions
    m = points.shape[0]
    for ch in nb.prange((m + CHUNK - 1) // CHUNK):
        capacity = range_capacity(reach, cells)
        ranges = np.empty((capacity, 2), dtype=np.int64)
        shifts = np.empty((capacity, 2))
        for q in range(ch * CHUNK, min(m, (ch + 1) * CHUNK)):
            x = points[q, 0]
            y = points[q, 1]
            wsum = 0.0
            acc0 = 0.0
            acc1 = 0.0
            for r in range(candidate_ranges(x, y, reach, cells, ranges, shifts)):
                w, a0, a1 = _slice_sums(sorted_positions, values, ranges[r, 0], ranges[r, 1], shifts[r, 0] - x,
                                        shifts[r, 1] - y, re, floor)
                wsum += w
                acc0 += a0
                acc1 += a1
            if wsum > 0.0:
                out[q, 0] = acc0 / wsum
                out[q, 1] = acc1 / wsum
            else:
                out[q, 0] = np.nan
                out[q, 1] = np.nan


@nb.njit(cache=True, parallel=True)
def later_of_close_pairs(positions, min_distance, lower, cell_size, ncx, ncy, order, start, out):
    """``out[j] = True`` if some particle ``i < j`` lies closer than ``min_distance`` (<= cell size)."""
    d2 = min_distance * min_distance
    for j in nb.prange(positions.shape[0]):
        x = positions[j, 0]
        y = positions[j, 1]
        cx, cy = _cell_of(x, y, lower, cell_size, ncx, ncy)
        found = False
        for ix in range(max(cx - 1, 0), min(cx + 2, ncx)):
            # cells are numbered column by column, so the three cells of a column are one slice
            for s in range(start[ix * ncy + max(cy - 1, 0)], start[ix * ncy + min(cy + 2, ncy)]):
                i = order[s]
                dx = positions[i, 0] - x
                dy = positions[i, 1] - y
                found |= (i < j) & (dx * dx + dy * dy < d2)
        out[j] = found


@nb.njit(cache=True, parallel=True)
def bilinear_gradient(points, padded, lower, dx, dy, out):
    """Gradient of the bilinear shape function (seed slide "Pressure gradient") at ``points``.

    ``padded`` is the cell-centred pressure with one ghost layer, centre of ``padded[i, j]`` at
    ``lower + ((i - 0.5) dx, (j - 0.5) dy)``. With xi, eta the local coordinates of the point in the
    quad P, E, N, NE of centres around it:
    dp/dx = [(p_E - p_P)(1 - eta) + (p_NE - p_N) eta]/dx, dp/dy likewise.
    """
    nxp = padded.shape[0] - 1
    nyp = padded.shape[1] - 1
    for m in nb.prange(points.shape[0]):
        sx = (points[m, 0] - lower[0]) / dx + 0.5
        sy = (points[m, 1] - lower[1]) / dy + 0.5
        i = min(max(int(np.floor(sx)), 0), nxp - 1)
        j = min(max(int(np.floor(sy)), 0), nyp - 1)
        xi = sx - i
        eta = sy - j
        p_p = padded[i, j]
        p_e = padded[i + 1, j]
        p_n = padded[i, j + 1]
        p_ne = padded[i + 1, j + 1]
        out[m, 0] = ((p_e - p_p) * (1.0 - eta) + (p_ne - p_n) * eta) / dx
        out[m, 1] = ((p_n - p_p) * (1.0 - xi) + (p_ne - p_e) * xi) / dy
