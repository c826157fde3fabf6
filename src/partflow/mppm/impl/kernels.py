"""Numba kernels of MPPM: weighted particle-to-point interpolation and the bilinear pressure gradient.

Interpolation (seed slide "Pressure equation", facial velocity interpolation):

    f(x) = sum_p f_p w(|x_p - x|, re) / sum_p w(|x_p - x|, re),   w(r, re) = re/r - 1 (r < re).

``w`` is singular at r = 0; distances are floored at ``1e-9 re`` so a particle sitting on the
point dominates instead of dividing by zero. Points are scanned through a cell list of side re.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from partflow.operators.impl.neighbour_kernels import counting_sort_by_cell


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


@nb.njit(cache=True, parallel=True)
def weighted_interpolation(points, positions, values, re, lower, cell_size, ncx, ncy, order, start, out):
    """``out[m] = sum_p values[p] w_pm / sum_p w_pm`` for 2-component ``values``; NaN if no particle
    lies within re. The cell size must be at least re."""
    floor = 1e-9 * re
    for m in nb.prange(points.shape[0]):
        x = points[m, 0]
        y = points[m, 1]
        cx, cy = _cell_of(x, y, lower, cell_size, ncx, ncy)
        wsum = 0.0
        acc0 = 0.0
        acc1 = 0.0
        for ix in range(max(cx - 1, 0), min(cx + 2, ncx)):
            for iy in range(max(cy - 1, 0), min(cy + 2, ncy)):
                c = ix * ncy + iy
                for s in range(start[c], start[c + 1]):
                    p = order[s]
                    dx = positions[p, 0] - x
                    dy = positions[p, 1] - y
                    r = np.sqrt(dx * dx + dy * dy)
                    if r < re:
                        w = re / max(r, floor) - 1.0
                        wsum += w
                        acc0 += w * values[p, 0]
                        acc1 += w * values[p, 1]
        if wsum > 0.0:
            out[m, 0] = acc0 / wsum
            out[m, 1] = acc1 / wsum
        else:
            out[m, 0] = np.nan
            out[m, 1] = np.nan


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
            for iy in range(max(cy - 1, 0), min(cy + 2, ncy)):
                c = ix * ncy + iy
                for s in range(start[c], start[c + 1]):
                    i = order[s]
                    if i < j:
                        dx = positions[i, 0] - x
                        dy = positions[i, 1] - y
                        if dx * dx + dy * dy < d2:
                            found = True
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
