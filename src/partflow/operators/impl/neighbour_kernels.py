"""Numba kernels of the cell-linked-list neighbour search (1-D and 2-D, bounded or periodic).

Particles are binned by a counting sort into ``ncx x ncy`` cells numbered column by column
(``c = cx * ncy + cy``; 1-D: ``ncy = 1``); the grid of :func:`partflow.operators.neighbours._search_grid`
has columns at least r_e wide and rows about r_e/4 high. A query point at ``(x, y)`` scans the
columns within r_e of it and, in each, only the run of rows that the disc of radius r_e crosses:
with ``g`` the x-gap to the column, the rows that meet ``[y - e, y + e]``, ``e = sqrt(r_e^2 - g^2)``.
Such a run is one contiguous slice of the sorted particles (two or three when it wraps a periodic
direction), so the scan visits about 1.9x the neighbours in three slices, instead of the 2.9x
of a 3 x 3 block of cells of side r_e in nine. Periodic directions use the
minimum image: each wrapped column or run comes with the shift (+-length) that is added to its
particles' coordinate, and since r_e < length/2 at most one image of a particle lies within r_e.
Output is CSR (``indptr``, ``indices``), self excluded, neighbours in scan order.
"""

from __future__ import annotations

from collections import namedtuple

import numba as nb
import numpy as np

#: Relative and absolute (times the coordinate scale) widening of r_e when choosing the cells to
#: scan, so that round-off in the coordinates can never drop a particle that passes r^2 <= r_e^2.
REACH_RELATIVE = 1e-9
REACH_ABSOLUTE = 1e-12

#: The cell list of :func:`build_cell_list`. ``order[s]``: particle in sorted slot ``s``;
#: ``slot[i]``: slot of particle ``i``; cell ``c`` holds slots ``start[c]:start[c+1]``;
#: ``sorted_positions[:, s] = positions[order[s]]`` (``(2, n)``: x then y rows, so the scans load
#: each coordinate contiguously; y = 0 in 1-D); ``lower``,
#: ``lengths``, ``periodic`` and ``counts`` (cells per direction) have two entries (1-D: a
#: single bounded row of length 1); ``slack`` is the absolute widening of the reach.
CellList = namedtuple("CellList", ["order", "slot", "start", "sorted_positions", "lower", "lengths", "periodic",
                                   "counts", "slack"])


@nb.njit(cache=True)
def cell_coordinates(positions, lower, lengths, periodic, cells_per_dim):
    """Integer cell coordinate of each particle in each direction (clipped or wrapped)."""
    n, d = positions.shape
    coords = np.empty((n, d), dtype=np.int64)
    for i in range(n):
        for k in range(d):
            coords[i, k] = _cell_of(positions[i, k], lower[k], lengths[k], periodic[k], cells_per_dim[k])
    return coords


@nb.njit(cache=True, inline="always")
def _cell_of(x, lower, length, periodic, cells):
    """Cell of coordinate ``x`` in one direction: ``floor((x - lower)/length * cells)``, wrapped or clipped."""
    u = x - lower
    if periodic:
        u -= length * np.floor(u / length)
    c = int(np.floor(u / length * cells))
    return min(max(c, 0), cells - 1)


@nb.njit(cache=True)
def wrap_periodic(positions, lower, upper, periodic):
    """Copy of ``positions`` with the periodic coordinates outside ``[lower, upper)`` wrapped into it
    (``lower + (x - lower) mod length``, as ``numpy.mod``; a result that rounds up to ``upper``
    becomes ``lower``)."""
    out = positions.copy()
    n, d = positions.shape
    for k in range(d):
        if not periodic[k]:
            continue
        length = upper[k] - lower[k]
        for i in range(n):
            if out[i, k] < lower[k] or out[i, k] >= upper[k]:
                x = lower[k] + (out[i, k] - lower[k]) % length
                out[i, k] = lower[k] if x >= upper[k] else x
    return out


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

    Returns ``(-1, 0.0)`` when the cell lies outside a bounded direction; ``|offset| <= ncell``.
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
    """Bin ``positions`` (``(n, d)``) into the ``cells_per_dim`` grid of the box; returns a :data:`CellList`."""
    n, d = positions.shape
    low = np.zeros(2)
    length = np.ones(2)
    wrap = np.zeros(2, dtype=np.bool_)
    counts = np.ones(2, dtype=np.int64)
    scale = 0.0
    for k in range(d):
        low[k], length[k], wrap[k], counts[k] = lower[k], lengths[k], periodic[k], cells_per_dim[k]
        scale = max(scale, abs(lower[k]) + lengths[k])
    cell_index = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = _cell_of(positions[i, 0], low[0], length[0], wrap[0], counts[0]) * counts[1]
        if d == 2:
            c += _cell_of(positions[i, 1], low[1], length[1], wrap[1], counts[1])
        cell_index[i] = c
    order, start = counting_sort_by_cell(cell_index, counts[0] * counts[1])
    slot = np.empty(n, dtype=np.int64)
    sorted_positions = np.empty((2, n))
    for s in range(n):
        p = order[s]
        slot[p] = s
        sorted_positions[0, s] = positions[p, 0]
        sorted_positions[1, s] = positions[p, 1] if d == 2 else 0.0
    return CellList(order, slot, start, sorted_positions, low, length, wrap, counts, REACH_ABSOLUTE * scale)


@nb.njit(cache=True)
def reach_of(radius, cells):
    """``radius`` widened by :data:`REACH_RELATIVE` and the cell list's absolute slack."""
    return radius * (1.0 + REACH_RELATIVE) + cells.slack


@nb.njit(cache=True)
def range_capacity(reach, cells):
    """Largest number of slices :func:`candidate_ranges` can return for ``reach``: one per column,
    three (images -1, 0, +1) per column when y is periodic (r_e < period/2, so runs span < 2 periods)."""
    columns = 2 * int(min(np.ceil(reach * cells.counts[0] / cells.lengths[0]), cells.counts[0])) + 1
    return columns * (3 if cells.periodic[1] else 1)


@nb.njit(cache=True, inline="always")
def candidate_ranges(x, y, reach, cells, ranges, shifts):
    """Slices of sorted slots that hold every particle within ``reach`` of ``(x, y)``.

    Writes ``ranges[r] = (first, end)`` and the periodic image shift ``shifts[r] = (sx, sy)`` to add
    to those particles' coordinates; returns the number of slices (at most :func:`range_capacity`).
    ``(x, y)`` must lie in the box (periodic coordinates wrapped), as ``_check_cloud`` ensures.
    """
    # Every field is read once here: attribute reads inside the loops cost reference counting.
    start = cells.start
    ncx, ncy = cells.counts[0], cells.counts[1]
    lx, ly = cells.lengths[0], cells.lengths[1]
    wrap_x, wrap_y = cells.periodic[0], cells.periodic[1]
    per_x = ncx / lx
    per_y = ncy / ly
    width = lx / ncx
    u = x - cells.lower[0]
    v = y - cells.lower[1]
    cx = min(max(int(np.floor(u * per_x)), 0), ncx - 1)
    kx = int(min(np.ceil(reach * per_x), ncx))
    count = 0
    for a in range(-kx, kx + 1):
        col, shift_x = _adjacent_cell(cx, a, ncx, lx, wrap_x)
        if col < 0:
            continue
        gap = max(max((cx + a) * width - u, u - (cx + a + 1) * width), 0.0)
        if gap > reach:
            continue
        extent = min(np.sqrt(reach * reach - gap * gap), ly)
        lo = int(np.floor((v - extent) * per_y))
        hi = int(np.floor((v + extent) * per_y))
        base = col * ncy
        if not wrap_y:
            lo = max(lo, 0)
            hi = min(hi, ncy - 1)
            if lo <= hi:
                ranges[count, 0] = start[base + lo]
                ranges[count, 1] = start[base + hi + 1]
                shifts[count, 0] = shift_x
                shifts[count, 1] = 0.0
                count += 1
            continue
        for image in range(-1 if lo < 0 else 0, 2 if hi >= ncy else 1):
            ranges[count, 0] = start[base + max(lo - image * ncy, 0)]
            ranges[count, 1] = start[base + min(hi - image * ncy, ncy - 1) + 1]
            shifts[count, 0] = shift_x
            shifts[count, 1] = image * ly
            count += 1
    return count


@nb.njit(cache=True)
def scan_buffers(reach, cells, width):
    """Per-thread scratch: slices and shifts for :func:`candidate_ranges` and ``(j, x_j - x_i,
    y_j - y_i)`` for ``width - 1`` neighbours of one particle."""
    capacity = range_capacity(reach, cells)
    return (np.empty((capacity, 2), dtype=np.int64), np.empty((capacity, 2)),
            np.empty(width, dtype=np.int64), np.empty(width), np.empty(width))


@nb.njit(cache=True, inline="always")
def gather_neighbours(i, positions, r_e, reach, cells, buffers, store=True, guard=False):
    """Neighbours of particle ``i`` within r_e (``r^2 <= r_e^2``, self excluded); returns their number.

    With ``store`` the buffers receive the index j, x_j - x_i and y_j - y_i (minimum image through
    the periodic shifts); the neighbour buffers need one slot more than the neighbours. With
    ``guard`` (buffers sized by a guess) the scan stops and returns the buffer size when the
    candidates of the next slice might not fit. Slots and the count are unsigned, which spares
    numba's negative-index wrap-around on every access (the scan is about 12 % faster).
    """
    ranges, shifts, buf_j, buf_x, buf_y = buffers
    order = cells.order
    sorted_positions = cells.sorted_positions
    xi = positions[i, 0]
    yi = positions[i, 1] if positions.shape[1] == 2 else 0.0
    own = np.uint64(cells.slot[i])
    r_e2 = r_e * r_e
    one = np.uint64(1)
    count = np.uint64(0)
    for r in range(candidate_ranges(xi, yi, reach, cells, ranges, shifts)):
        ox = shifts[r, 0] - xi
        oy = shifts[r, 1] - yi
        s = np.uint64(ranges[r, 0])
        end = np.uint64(ranges[r, 1])
        if guard and count + (end - s) >= np.uint64(buf_j.size):
            return np.int64(buf_j.size)
        while s < end:
            # Branch-free compaction: always write, advance only for a neighbour (the test is
            # true for about half of the candidates, so a branch would mispredict often).
            dx = sorted_positions[np.uint64(0), s] + ox
            dy = sorted_positions[one, s] + oy
            if store:
                buf_j[count] = order[s]
                buf_x[count] = dx
                buf_y[count] = dy
            count += np.uint64((dx * dx + dy * dy <= r_e2) & (s != own))
            s += one
    return np.int64(count)


CHUNK = 256


@nb.njit(cache=True, parallel=True)
def count_neighbours(positions, r_e, cells):
    """``indptr`` of the neighbour lists (prefix sum of the neighbour counts)."""
    n = positions.shape[0]
    counts = np.zeros(n + 1, dtype=np.int64)
    reach = reach_of(r_e, cells)
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = scan_buffers(reach, cells, 1)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            counts[i + 1] = gather_neighbours(i, positions, r_e, reach, cells, buffers, False)
    for i in range(n):
        counts[i + 1] += counts[i]
    return counts


@nb.njit(cache=True)
def max_row_length(indptr):
    """Longest row of a CSR ``indptr``."""
    longest = 0
    for i in range(indptr.size - 1):
        longest = max(longest, indptr[i + 1] - indptr[i])
    return longest


@nb.njit(cache=True, parallel=True)
def _fill_neighbours(positions, r_e, cells, indptr, indices):
    n = positions.shape[0]
    width = max_row_length(indptr) + 1
    reach = reach_of(r_e, cells)
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = scan_buffers(reach, cells, width)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            count = gather_neighbours(i, positions, r_e, reach, cells, buffers)
            for k in range(count):
                indices[indptr[i] + k] = buffers[2][k]


@nb.njit(cache=True)
def neighbour_csr(positions, r_e, lower, lengths, periodic, cells_per_dim):
    """CSR neighbour lists within ``r_e`` (self excluded) via the cell list."""
    cells = build_cell_list(positions, lower, lengths, periodic, cells_per_dim)
    indptr = count_neighbours(positions, r_e, cells)
    indices = np.empty(indptr[-1], dtype=np.int32)
    _fill_neighbours(positions, r_e, cells, indptr, indices)
    return indptr, indices
