"""Numba kernels of MPPM: particle-to-point interpolation, the projection's face correction and the
bilinear pressure gradient.

Interpolation (Hwang's slide "Pressure equation", facial velocity interpolation):

    f(x) = sum_p f_p w(|x_p - x|, r_e) / sum_p w(|x_p - x|, r_e),   w(r, r_e) = r_e/r - 1 (r < r_e).

:func:`quadratic_interpolation` fits ``f ~ c . (1, dx, dy, dx^2, dx dy, dy^2)`` by weighted least
squares with the same weight and returns ``c_0`` (exact for quadratic fields).

``w`` is singular at r = 0; distances are floored at ``1e-9 r_e`` so a particle sitting on the
point dominates instead of dividing by zero. Each point scans the particles of the neighbour-search
cell list (:func:`partflow.operators.impl.neighbour_kernels.candidate_ranges`); the close-pair test
of particle management uses a plain cell list of side ``>=`` the minimum distance. Slots that start
from a loaded offset are unsigned, which spares numba's negative-index wrap-around on each access.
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
def _slice_sums(sorted_positions, values, first, end, ox, oy, r_e, floor):
    """``(sum w, sum w f)`` over the sorted particles ``first:end`` at offset ``(ox, oy)`` from the
    point (a loop without stores, so its sums run in SIMD lanes reproducibly)."""
    wsum = 0.0
    acc = 0.0
    for s in range(np.uint64(first), np.uint64(end)):
        dx = sorted_positions[np.uint64(0), s] + ox
        dy = sorted_positions[np.uint64(1), s] + oy
        dist = np.sqrt(dx * dx + dy * dy)
        w = r_e / max(dist, floor) - 1.0 if dist < r_e else 0.0
        wsum += w
        acc += w * values[s]
    return wsum, acc


@nb.njit(cache=True)
def _slice_scratch(reach, cells):
    """Per-thread ``(ranges, shifts)`` for :func:`candidate_ranges`."""
    capacity = range_capacity(reach, cells)
    return np.empty((capacity, 2), dtype=np.int64), np.empty((capacity, 2))


@nb.njit(cache=True, parallel=True)
def weighted_interpolation(points, values, r_e, cells, out):
    """``out[m] = sum_p f_p w_pm / sum_p w_pm`` over the particles within r_e of ``points[m]``
    (NaN if there is none), for one component: ``cells`` is the cell list of the particles and
    ``values`` (``(n,)``) is in its sorted order. One component per call, because each face of the
    pressure mesh needs only its normal velocity."""
    floor = 1e-9 * r_e
    reach = reach_of(r_e, cells)
    sorted_positions = cells.sorted_positions
    m = points.shape[0]
    for ch in nb.prange((m + CHUNK - 1) // CHUNK):
        ranges, shifts = _slice_scratch(reach, cells)
        for q in range(ch * CHUNK, min(m, (ch + 1) * CHUNK)):
            x = points[q, 0]
            y = points[q, 1]
            wsum = 0.0
            acc = 0.0
            for r in range(candidate_ranges(x, y, reach, cells, ranges, shifts)):
                w, a = _slice_sums(sorted_positions, values, ranges[r, 0], ranges[r, 1], shifts[r, 0] - x,
                                   shifts[r, 1] - y, r_e, floor)
                wsum += w
                acc += a
            out[q] = acc / wsum if wsum > 0.0 else np.nan


QUADRATIC_TERMS = 6
PIVOT_FLOOR = 1e-12


@nb.njit(cache=True, inline="always")
def _quadratic_basis(dx, dy, basis):
    basis[0] = 1.0
    basis[1] = dx
    basis[2] = dy
    basis[3] = dx * dx
    basis[4] = dx * dy
    basis[5] = dy * dy


@nb.njit(cache=True)
def _constant_term(moment, rhs):
    """Gaussian elimination with partial pivoting of ``moment c = rhs`` (6 x 6, two right-hand
    sides, both overwritten); returns ``(c_0 of column 0, c_0 of column 1, ok)``, ``ok`` False when a
    pivot falls below :data:`PIVOT_FLOOR` times the largest diagonal entry (the matrix is singular
    when there are fewer than six neighbours or all lie on one conic: a line, two lines, a circle)."""
    n = QUADRATIC_TERMS
    scale = 0.0
    for k in range(n):
        scale = max(scale, abs(moment[k, k]))
    for k in range(n):
        p = k
        for r in range(k + 1, n):
            if abs(moment[r, k]) > abs(moment[p, k]):
                p = r
        if abs(moment[p, k]) <= PIVOT_FLOOR * scale:
            return 0.0, 0.0, False
        if p != k:
            for c in range(n):
                moment[k, c], moment[p, c] = moment[p, c], moment[k, c]
            rhs[k, 0], rhs[p, 0] = rhs[p, 0], rhs[k, 0]
            rhs[k, 1], rhs[p, 1] = rhs[p, 1], rhs[k, 1]
        for r in range(k + 1, n):
            f = moment[r, k] / moment[k, k]
            for c in range(k, n):
                moment[r, c] -= f * moment[k, c]
            rhs[r, 0] -= f * rhs[k, 0]
            rhs[r, 1] -= f * rhs[k, 1]
    for k in range(n - 1, -1, -1):
        for c in range(k + 1, n):
            rhs[k, 0] -= moment[k, c] * rhs[c, 0]
            rhs[k, 1] -= moment[k, c] * rhs[c, 1]
        rhs[k, 0] /= moment[k, k]
        rhs[k, 1] /= moment[k, k]
    return rhs[0, 0], rhs[0, 1], True


@nb.njit(cache=True, parallel=True)
def quadratic_interpolation(points, values, r_e, cells, out):
    """Weighted least-squares fit of a quadratic to the particles within r_e of each point:

        min_c sum_p w(r_pm, r_e) (f_p - c . b(x_p - x_m))^2,   b = (1, dx, dy, dx^2, dx dy, dy^2)/r_e^k,

    ``out[m] = c_0`` (exact for quadratic fields, error O(r_e^3) instead of the weighted average's
    O(r_e^2) smoothing). Points whose moment matrix is (numerically) singular (:func:`_constant_term`)
    take the weighted average; NaN if no particle lies within r_e. The fit is not bounded by the
    neighbours' values: next to a jump in the data (the lid corners) it can overshoot them."""
    floor = 1e-9 * r_e
    inv_r_e = 1.0 / r_e
    reach = reach_of(r_e, cells)
    sorted_positions = cells.sorted_positions
    m = points.shape[0]
    for ch in nb.prange((m + CHUNK - 1) // CHUNK):
        ranges, shifts = _slice_scratch(reach, cells)
        moment = np.empty((QUADRATIC_TERMS, QUADRATIC_TERMS))
        rhs = np.empty((QUADRATIC_TERMS, 2))
        basis = np.empty(QUADRATIC_TERMS)
        for q in range(ch * CHUNK, min(m, (ch + 1) * CHUNK)):
            x = points[q, 0]
            y = points[q, 1]
            moment[:] = 0.0
            rhs[:] = 0.0
            for r in range(candidate_ranges(x, y, reach, cells, ranges, shifts)):
                for s in range(np.uint64(ranges[r, 0]), np.uint64(ranges[r, 1])):
                    dx = sorted_positions[0, s] + shifts[r, 0] - x
                    dy = sorted_positions[1, s] + shifts[r, 1] - y
                    dist = np.sqrt(dx * dx + dy * dy)
                    if dist >= r_e:
                        continue
                    w = r_e / max(dist, floor) - 1.0
                    _quadratic_basis(dx * inv_r_e, dy * inv_r_e, basis)
                    for a in range(QUADRATIC_TERMS):
                        wa = w * basis[a]
                        rhs[a, 0] += wa * values[s, 0]
                        rhs[a, 1] += wa * values[s, 1]
                        for b in range(a, QUADRATIC_TERMS):
                            moment[a, b] += wa * basis[b]
            wsum = moment[0, 0]
            if wsum <= 0.0:
                out[q, 0] = np.nan
                out[q, 1] = np.nan
                continue
            mean0 = rhs[0, 0] / wsum
            mean1 = rhs[0, 1] / wsum
            for a in range(QUADRATIC_TERMS):
                for b in range(a):
                    moment[a, b] = moment[b, a]
            c0, c1, ok = _constant_term(moment, rhs)
            out[q, 0] = c0 if ok else mean0
            out[q, 1] = c1 if ok else mean1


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
            first, end = start[ix * ncy + max(cy - 1, 0)], start[ix * ncy + min(cy + 2, ncy)]
            for s in range(np.uint64(first), np.uint64(end)):
                i = order[s]
                dx = positions[i, 0] - x
                dy = positions[i, 1] - y
                found |= (i < j) & (dx * dx + dy * dy < d2)
        out[j] = found


@nb.njit(cache=True)
def thin_crowded_cells(positions, keep, lower, upper, ncx, ncy, max_per_cell):
    """Rules 2 and 3 of :func:`partflow.mppm.particles.manage_particles` on the ``ncx x ncy``
    lattice of the box: of the particles still kept (``keep``, updated in place) each cell keeps
    its first ``max_per_cell`` in index order; returns the number removed and the empty cells
    (ascending cell index ``cx ncy + cy``)."""
    lx = upper[0] - lower[0]
    ly = upper[1] - lower[1]
    counts = np.zeros(ncx * ncy, dtype=np.int64)
    crowded = 0
    for p in range(positions.shape[0]):
        if not keep[p]:
            continue
        cx = min(max(int((positions[p, 0] - lower[0]) / lx * ncx), 0), ncx - 1)
        cy = min(max(int((positions[p, 1] - lower[1]) / ly * ncy), 0), ncy - 1)
        c = cx * ncy + cy
        if counts[c] >= max_per_cell:
            keep[p] = False
            crowded += 1
        else:
            counts[c] += 1
    empty = np.empty(ncx * ncy, dtype=np.int64)
    holes = 0
    for c in range(ncx * ncy):
        if counts[c] == 0:
            empty[holes] = c
            holes += 1
    return crowded, empty[:holes]


@nb.njit(cache=True)
def clip_into_box(positions, low_x, high_x, low_y, high_y, moved):
    """In place: each coordinate clipped into ``[low, high]`` (as ``numpy.clip``: a NaN stays NaN);
    ``moved[i]`` True where particle ``i`` was outside."""
    for i in range(positions.shape[0]):
        x = positions[i, 0]
        y = positions[i, 1]
        moved[i] = (x < low_x) | (x > high_x) | (y < low_y) | (y > high_y)
        positions[i, 0] = np.minimum(np.maximum(x, low_x), high_x)
        positions[i, 1] = np.minimum(np.maximum(y, low_y), high_y)


@nb.njit(cache=True)
def clip_out_of_step(positions, margin, low_x, high_y, step_height, outlet, keep):
    """In place, for the backward-facing step (:meth:`partflow.mppm.step.StepGeometry.constrain`): y
    clipped into ``[margin, high_y]``, x raised to ``low_x``, and a particle inside the step block
    widened by ``margin`` put on its nearer face (up, or right when that is shorter); ``keep[i]``
    False past ``outlet``."""
    top = step_height + margin
    for i in range(positions.shape[0]):
        x = np.maximum(positions[i, 0], low_x)  # numpy's maximum and minimum: a NaN stays NaN
        y = np.minimum(np.maximum(positions[i, 1], margin), high_y)
        if (x < margin) & (y < top):
            if top - y <= margin - x:
                y = top
            else:
                x = margin
        positions[i, 0] = x
        positions[i, 1] = y
        keep[i] = x < outlet


@nb.njit(cache=True)
def fill_blocked_cells(values, targets, sources):
    """In place on the flat cell array ``values``: in the order of ``targets``, each target takes the
    mean of ``values`` over its sources ``>= 0`` (:attr:`partflow.mesh.PressureMesh.blocked_fill_order`)."""
    for k in range(targets.size):
        total = 0.0
        count = 0.0
        for m in range(sources.shape[1]):
            s = sources[k, m]
            if s >= 0:
                total += values[s]
                count += 1.0
        values[targets[k]] = total / count


@nb.njit(cache=True, parallel=True)
def bilinear_gradient(points, padded, lower, dx, dy, out):
    """Gradient of the bilinear shape function (Hwang's slide "Pressure gradient") at ``points``.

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


@nb.njit(cache=True, parallel=True)
def corrected_face_velocities(u_face, v_face, pressure, open_x, open_y, factor, dx, dy, u_out, v_out):
    """The projection's face correction (Hwang's slide "Pressure equation") into ``u_out``, ``v_out``:
    ``u_e = u_e* - factor (p_E - p_P)/dx`` on the open x-faces, ``v_n = v_n* - factor (p_N - p_P)/dy``
    on the open y-faces (``factor = dt/rho``), every other face copied (the outer box faces are
    closed: they have one cell only)."""
    nx, ny = pressure.shape
    for i in nb.prange(nx + 1):
        for j in range(ny):
            u = u_face[i, j]
            if 0 < i < nx and open_x[i, j]:
                u -= factor * ((pressure[i, j] - pressure[i - 1, j]) / dx)
            u_out[i, j] = u
    for i in nb.prange(nx):
        for j in range(ny + 1):
            v = v_face[i, j]
            if 0 < j < ny and open_y[i, j]:
                v -= factor * ((pressure[i, j] - pressure[i, j - 1]) / dy)
            v_out[i, j] = v
