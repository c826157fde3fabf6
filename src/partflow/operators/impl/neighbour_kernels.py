"""Numba kernels of the cell-linked-list neighbour search.

Particles are binned into cells of side >= re by a counting sort; each particle then scans
the 3^d surrounding cells. Periodic directions use the minimum image. Output is CSR
(``indptr``, ``indices``), self excluded, neighbours listed in cell order.
"""

from __future__ import annotations

import numba as nb
import numpy as np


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


@nb.njit(cache=True)
def build_cell_list(positions, lower, lengths, periodic, cells_per_dim):
    """Bin particles into cells: ``(coords, order, start, sorted_positions, capacity)``.

    ``sorted_positions[s] = positions[order[s]]`` so that the candidate loops read memory in
    cell order; ``capacity`` bounds the candidates of any particle (the fullest 3^d block).
    """
    n, d = positions.shape
    coords = cell_coordinates(positions, lower, lengths, periodic, cells_per_dim)
    ny = cells_per_dim[1] if d == 2 else 1
    cell_index = np.empty(n, dtype=np.int64)
    for i in range(n):
        cell_index[i] = coords[i, 0] * ny + (coords[i, 1] if d == 2 else 0)
    cell_count = cells_per_dim[0] * ny
    order, start = counting_sort_by_cell(cell_index, cell_count)
    sorted_positions = np.empty((n, 2))
    for s in range(n):
        sorted_positions[s, 0] = positions[order[s], 0]
        sorted_positions[s, 1] = positions[order[s], 1] if d == 2 else 0.0
    occupancy = 0
    for c in range(cell_count):
        occupancy = max(occupancy, start[c + 1] - start[c])
    capacity = occupancy * (3 if d == 1 else 9) + 1
    return coords, order, start, sorted_positions, capacity


@nb.njit(cache=True)
def neighbour_buffers(capacity):
    """Scratch ``(j, x_j - x_i, y_j - y_i, r^2)`` arrays for one particle's candidates."""
    return (np.empty(capacity, dtype=np.int64), np.empty(capacity), np.empty(capacity), np.empty(capacity))


@nb.njit(cache=True, inline="always")
def gather_neighbours(i, positions, re2, lengths, periodic, cells_per_dim, cells, buffers, store=True):
    """Neighbours of particle ``i`` within re (self excluded) into ``buffers``; returns their number.

    The buffers receive the index j, x_j - x_i and y_j - y_i (minimum image through the
    periodic cell shifts) and the squared distance; ``store=False`` only counts.
    """
    coords, order, start, sorted_positions, _ = cells
    buf_j, buf_x, buf_y, buf_r2 = buffers
    d = positions.shape[1]
    ny = cells_per_dim[1] if d == 2 else 1
    b_low = -1 if d == 2 else 0
    b_high = 2 if d == 2 else 1
    xi = positions[i, 0]
    yi = positions[i, 1] if d == 2 else 0.0
    count = 0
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
            ox = sx - xi
            oy = sy - yi
            for s in range(start[cell], start[cell + 1]):
                # Branch-free compaction: always write, advance only for a neighbour (the test is
                # true for about a third of the candidates, so a branch would mispredict often).
                dx = sorted_positions[s, 0] + ox
                dy = sorted_positions[s, 1] + oy
                r2 = dx * dx + dy * dy
                j = order[s]
                if store:
                    buf_j[count] = j
                    buf_x[count] = dx
                    buf_y[count] = dy
                    buf_r2[count] = r2
                count += (r2 <= re2) & (j != i)
    return count


CHUNK = 256


@nb.njit(cache=True, parallel=True)
def count_neighbours(positions, re, lengths, periodic, cells_per_dim, cells):
    """``indptr`` of the neighbour lists (prefix sum of the neighbour counts)."""
    n = positions.shape[0]
    counts = np.zeros(n + 1, dtype=np.int64)
    re2 = re * re
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = neighbour_buffers(cells[4])
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            counts[i + 1] = gather_neighbours(i, positions, re2, lengths, periodic, cells_per_dim, cells, buffers,
                                              False)
    for i in range(n):
        counts[i + 1] += counts[i]
    return counts


@nb.njit(cache=True, parallel=True)
def _fill_neighbours(positions, re, lengths, periodic, cells_per_dim, cells, indptr, indices):
    n = positions.shape[0]
    re2 = re * re
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = neighbour_buffers(cells[4])
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            count = gather_neighbours(i, positions, re2, lengths, periodic, cells_per_dim, cells, buffers)
            for k in range(count):
                indices[indptr[i] + k] = buffers[0][k]


@nb.njit(cache=True)
def neighbour_csr(positions, re, lower, lengths, periodic, cells_per_dim):
    """CSR neighbour lists within ``re`` (self excluded) via a cell-linked list."""
    cells = build_cell_list(positions, lower, lengths, periodic, cells_per_dim)
    indptr = count_neighbours(positions, re, lengths, periodic, cells_per_dim, cells)
    indices = np.empty(indptr[-1], dtype=np.int32)
    _fill_neighbours(positions, re, lengths, periodic, cells_per_dim, cells, indptr, indices)
    return indptr, indices
