"""Numba kernels of the cell-linked-list neighbour search.

Particles are binned into cells of side >= re by a counting sort; each particle then scans
the 3^d surrounding cells. Periodic directions use the minimum image. Output is CSR
(``indptr``, ``indices``), self excluded, neighbours listed in cell order.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def minimum_image(delta: float, length: float, periodic: bool) -> float:
    """Minimum-image difference for positions already wrapped into the box (|delta| < length)."""
    if periodic:
        if delta > 0.5 * length:
            return delta - length
        if delta < -0.5 * length:
            return delta + length
    return delta


@nb.njit(cache=True)
def cell_coordinates(positions, lower, lengths, periodic, cells_per_dim):
    """Integer cell coordinate of each particle in each direction (clipped or wrapped)."""
    n, d = positions.shape
    coords = np.empty((n, d), dtype=np.int64)
    for i in range(n):
        for k in range(d):
            x = positions[i, k] - lower[k]
            if periodic[k]:
                x -= lengths[k] * np.floor(x / lengths[k])
            c = int(np.floor(x / lengths[k] * cells_per_dim[k]))
            if c < 0:
                c = 0
            elif c >= cells_per_dim[k]:
                c = cells_per_dim[k] - 1
            coords[i, k] = c
    return coords


@nb.njit(cache=True)
def counting_sort_by_cell(cell_index, cell_count):
    """Stable counting sort: ``order`` lists particles cell by cell; ``start[c]:start[c+1]`` is cell c."""
    n = cell_index.size
    start = np.zeros(cell_count + 1, dtype=np.int64)
    for i in range(n):
        start[cell_index[i] + 1] += 1
    for c in range(cell_count):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell_index[i]
        order[fill[c]] = i
        fill[c] += 1
    return order, start


@nb.njit(cache=True, inline="always")
def _adjacent_cell(c, offset, ncell, length, periodic):
    """Cell ``c + offset`` in one direction and the shift to add to its particles' coordinate.

    Returns ``(-1, 0.0)`` when the cell lies outside a bounded direction. In a periodic
    direction the wrapped cell comes with a shift of +-length, so each image is tested on its
    own; since re < length/2 at most one image of a particle lies within re.
    """
    cc = c + offset
    if cc < 0:
        if not periodic:
            return -1, 0.0
        return cc + ncell, -length
    if cc >= ncell:
        if not periodic:
            return -1, 0.0
        return cc - ncell, length
    return cc, 0.0


@nb.njit(cache=True, parallel=True)
def _scan(positions, re2, lengths, periodic, cells_per_dim, coords, order, start, indptr, indices, fill):
    """Count (``fill`` False) or write (``fill`` True) the neighbours of every particle."""
    n, d = positions.shape
    ny = cells_per_dim[1] if d == 2 else 1
    b_low = -1 if d == 2 else 0
    b_high = 2 if d == 2 else 1
    for i in nb.prange(n):
        xi = positions[i, 0]
        yi = positions[i, 1] if d == 2 else 0.0
        count = 0
        pos = indptr[i] if fill else 0
        for a in range(-1, 2):
            cx, sx = _adjacent_cell(coords[i, 0], a, cells_per_dim[0], lengths[0], periodic[0])
            if cx < 0:
                continue
            for b in range(b_low, b_high):
                cy = 0
                sy = 0.0
                if d == 2:
                    cy, sy = _adjacent_cell(coords[i, 1], b, ny, lengths[1], periodic[1])
                    if cy < 0:
                        continue
                cell = cx * ny + cy
                for s in range(start[cell], start[cell + 1]):
                    j = order[s]
                    dx = positions[j, 0] + sx - xi
                    r2 = dx * dx
                    if d == 2:
                        dy = positions[j, 1] + sy - yi
                        r2 += dy * dy
                    if r2 <= re2 and j != i:
                        if fill:
                            indices[pos] = j
                            pos += 1
                        count += 1
        if not fill:
            indptr[i + 1] = count


@nb.njit(cache=True)
def _prefix_sum(indptr):
    for i in range(indptr.size - 1):
        indptr[i + 1] += indptr[i]


@nb.njit(cache=True)
def neighbour_csr(positions, re, lower, lengths, periodic, cells_per_dim):
    """CSR neighbour lists within ``re`` (self excluded) via a cell-linked list."""
    n, d = positions.shape
    coords = cell_coordinates(positions, lower, lengths, periodic, cells_per_dim)
    cell_index = coords[:, 0].copy()
    if d == 2:
        cell_index = coords[:, 0] * cells_per_dim[1] + coords[:, 1]
    cell_count = 1
    for k in range(d):
        cell_count *= cells_per_dim[k]
    order, start = counting_sort_by_cell(cell_index, cell_count)
    indptr = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    _scan(positions, re * re, lengths, periodic, cells_per_dim, coords, order, start, indptr, dummy, False)
    _prefix_sum(indptr)
    indices = np.empty(indptr[n], dtype=np.int32)
    _scan(positions, re * re, lengths, periodic, cells_per_dim, coords, order, start, indptr, indices, True)
    return indptr, indices
