"""Numba kernels that assemble the particle-smoothing (PS) and smoothing-difference (SD) operators.

Each kernel gathers a particle's neighbours from the cell list into per-chunk buffers (one
scan of the candidate slices, memory in cell order) and writes the particle's CSR row: the
diagonal first, then the neighbours; at the offsets of a counting pass, or (block layout, for
:func:`partflow.operators.padded_laplacian`) one block of ``CHUNK`` rows after another in a region
sized by the caller, the region's unused tail stored as explicit zeros. Distances are scaled by
``r_e`` (rho = r/r_e, x = dx/r_e) so the SD moment matrix is O(1) whatever the particle spacing.
Status codes per particle: 0 ok, 1 too few neighbours, 2 singular or ill-conditioned SD matrix.

The per-neighbour loops run in SIMD lanes: element-wise loops (which store) are compiled without
ZeroDivisionError checks (every divisor is guarded), and the sums are separate loops without
stores that may be reassociated. A loop that both stores and reassociates a sum would not be
reproducible: its vector path hides behind a run-time check that the buffers do not overlap
closely, and that check depends on where the allocator put them. Positions that start from a
loaded offset (a CSR row) are unsigned, which spares numba's negative-index wrap-around on each
access.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from partflow.operators.impl.moment_inverse import pivoted_inverse, sd_inverse_2d
from partflow.operators.impl.neighbour_kernels import CHUNK, gather_neighbours, max_row_length, reach_of, scan_buffers

STATUS_OK = 0
STATUS_TOO_FEW_NEIGHBOURS = 1
STATUS_ILL_CONDITIONED = 2

#: Element-wise kernels: no ZeroDivisionError checks, so their loops vectorise.
VECTOR = {"cache": True, "error_model": "numpy"}
#: Reductions (loops that only load): also reassociated, so the sums run in SIMD lanes.
REDUCE = {"cache": True, "error_model": "numpy", "fastmath": {"reassoc"}}


@nb.njit(cache=True)
def operator_indptr(indptr):
    """Row pointers of the operator matrices: each neighbour row plus its diagonal."""
    out = np.empty_like(indptr)
    for i in range(indptr.size):
        out[i] = indptr[i] + i
    return out


@nb.njit(cache=True, inline="always")
def _row_base(i, count, blocks, op_indptr, lengths, offset, limit, width):
    """Where row ``i`` (``count`` neighbours) starts: ``op_indptr[i]`` in the exact layout (``blocks``
    empty), else the block's running ``offset``, recorded in ``op_indptr[i]`` and ``lengths[i]``.
    Returns ``(base, next offset)``; base -1 when the row does not fit its block (or its buffers)."""
    if blocks.size == 0:
        return op_indptr[i], offset
    if count >= width - 1 or offset + count + 1 > limit:
        return -1, offset
    op_indptr[i] = offset
    lengths[i] = count
    return offset, offset + count + 1


@nb.njit(cache=True)
def _pad_block(op_indices, laplacian, gradient, want_laplacian, want_gradient, first, end, row):
    """Entries ``first:end`` (a block's unused tail) become explicit zeros in column ``row`` (the
    block's last row, whose extent they join)."""
    for s in range(first, end):
        op_indices[s] = row
        if want_laplacian:
            laplacian[s] = 0.0
        if want_gradient:
            for q in range(gradient.shape[0]):
                gradient[q, s] = 0.0


@nb.njit(**REDUCE)
def _sum(values, first, count):
    """``sum(values[first:first + count])`` in SIMD lanes."""
    acc = 0.0
    for k in range(np.uint64(first), np.uint64(first + count)):
        acc += values[k]
    return acc


@nb.njit(**VECTOR)
def _emit_row(data, base, count, coef, scale, factor):
    """Row ``base``: ``a_k = coef[k] scale`` (times ``factor[k]`` unless None) for the neighbours,
    then the diagonal ``-sum_k a_k`` first."""
    row = np.uint64(base + 1)
    for k in range(np.uint64(count)):
        data[row + k] = coef[k] * scale if factor is None else coef[k] * scale * factor[k]
    data[base] = -_sum(data, base + 1, count)


@nb.njit(**VECTOR)
def _ps_weights(buf_x, buf_y, count, inv_r_e2, weights, coef):
    """``weights[k] = w = 1/rho - 1`` and ``coef[k] = w/rho^2`` (0 unless 0 < rho < 1); returns how
    many neighbours have 0 < rho < 1."""
    used = 0
    for k in range(count):
        rho2 = (buf_x[k] * buf_x[k] + buf_y[k] * buf_y[k]) * inv_r_e2
        inside = (rho2 > 0.0) & (rho2 < 1.0)
        inv_rho = 1.0 / np.sqrt(rho2 if inside else 1.0)
        w = inv_rho - 1.0
        used += inside
        weights[k] = w
        coef[k] = w * inv_rho * inv_rho
    return used


@nb.njit(parallel=True, **VECTOR)
def particle_smoothing_kernel(positions, r_e, cells, op_indptr, op_indices, want_laplacian, want_gradient,
                              laplacian, gradient, status, blocks, width, lengths, used):
    """PS rows (Hwang's slide "Velocity Diffusion"), w = r_e/r - 1 for 0 < r < r_e:

    lap_i = 2d / sum_j w_ij * sum_j (phi_j - phi_i) w_ij / r_ij^2
    grad_i = d / sum_j w_ij * sum_j (phi_j - phi_i) (r_j - r_i) w_ij / r_ij^2

    Layout (exact or by blocks) as in :func:`smoothing_difference_kernel`.
    """
    n, d = positions.shape
    inv_r_e2 = 1.0 / (r_e * r_e)
    padded = blocks.size > 0
    width = width if padded else max_row_length(op_indptr)
    reach = reach_of(r_e, cells)
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = scan_buffers(reach, cells, width)
        buf_j, buf_x, buf_y = buffers[2], buffers[3], buffers[4]
        weights = np.empty(width)
        coef = np.empty(width)
        offset, limit = (blocks[ch], blocks[ch + 1]) if padded else (0, 0)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            count = gather_neighbours(i, positions, r_e, reach, cells, buffers, True, padded)
            base, offset = _row_base(i, count, blocks, op_indptr, lengths, offset, limit, width)
            if base < 0:
                used[ch] = -1
                break
            op_indices[base] = i
            row = np.uint64(base + 1)
            for k in range(np.uint64(count)):
                op_indices[row + k] = buf_j[k]
            if _ps_weights(buf_x, buf_y, count, inv_r_e2, weights, coef) == 0:
                status[i] = STATUS_TOO_FEW_NEIGHBOURS
                continue
            wsum = _sum(weights, 0, count)
            if want_laplacian:
                _emit_row(laplacian, base, count, coef, 2.0 * d / wsum * inv_r_e2, None)
            if want_gradient:
                for q in range(d):
                    _emit_row(gradient[q], base, count, coef, d / wsum * inv_r_e2, buf_x if q == 0 else buf_y)
            status[i] = STATUS_OK
        if padded and used[ch] >= 0:
            _pad_block(op_indices, laplacian, gradient, want_laplacian, want_gradient, offset, limit,
                       min(n, (ch + 1) * CHUNK) - 1)
            used[ch] = offset - blocks[ch]


@nb.njit(**VECTOR)
def _sd_tests(buf_x, buf_y, count, inv_r_e, tests):
    """Test vectors ``tests[:, k] = t_k = (x g2, y g2, x^2 g4, xy g4, y^2 g4)`` with x = dx/r_e,
    y = dy/r_e, rho = r/r_e, w = 1/rho - 1, g2 = w/rho^2, g4 = w/rho^4 (t = 0 unless 0 < rho < 1;
    1-D: y = 0, so rows 1, 3, 4 vanish); returns how many neighbours have 0 < rho < 1."""
    inv_r_e2 = inv_r_e * inv_r_e
    used = 0
    for k in range(count):
        rho2 = (buf_x[k] * buf_x[k] + buf_y[k] * buf_y[k]) * inv_r_e2
        inside = (rho2 > 0.0) & (rho2 < 1.0)
        used += inside
        x = buf_x[k] * inv_r_e
        y = buf_y[k] * inv_r_e
        inv_rho = 1.0 / np.sqrt(rho2 if inside else 1.0)
        inv_rho2 = inv_rho * inv_rho
        g2 = (inv_rho - 1.0) * inv_rho2
        g4 = g2 * inv_rho2
        tests[0, k] = g2 * x
        tests[1, k] = g2 * y
        tests[2, k] = g4 * x * x
        tests[3, k] = g4 * x * y
        tests[4, k] = g4 * y * y
    return used


@nb.njit(**REDUCE)
def _sd_moments(buf_x, buf_y, count, inv_r_e, tests):
    """The 16 weighted moments S[g](a, b) = sum_k g x^a y^b of one neighbourhood (Hwang's slides
    "Smoothing difference") from its test vectors: g2 {xx, xy, yy, xxx, xxy, xyy, yyy} and
    g4 {xxx, xxy, xyy, yyy, xxxx, xxxy, xxyy, xyyy, yyyy}."""
    a_xx = a_xy = a_yy = a_xxx = a_xxy = a_xyy = a_yyy = 0.0
    b_xxx = b_xxy = b_xyy = b_yyy = b_xxxx = b_xxxy = b_xxyy = b_xyyy = b_yyyy = 0.0
    for k in range(count):
        x = buf_x[k] * inv_r_e
        y = buf_y[k] * inv_r_e
        g2x, g2y, g4xx, g4yy = tests[0, k], tests[1, k], tests[2, k], tests[4, k]
        a_xx += g2x * x
        a_xy += g2x * y
        a_yy += g2y * y
        a_xxx += g2x * x * x
        a_xxy += g2x * x * y
        a_xyy += g2y * y * x
        a_yyy += g2y * y * y
        b_xxx += g4xx * x
        b_xxy += g4xx * y
        b_xyy += g4yy * x
        b_yyy += g4yy * y
        b_xxxx += g4xx * x * x
        b_xxxy += g4xx * x * y
        b_xxyy += g4xx * y * y
        b_xyyy += g4yy * x * y
        b_yyyy += g4yy * y * y
    return (a_xx, a_xy, a_yy, a_xxx, a_xxy, a_xyy, a_yyy,
            b_xxx, b_xxy, b_xyy, b_yyy, b_xxxx, b_xxxy, b_xxyy, b_xyyy, b_yyyy)


@nb.njit(cache=True)
def _sd_moment_matrix(moments, d, cmat):
    """Fill C from the moments of :func:`_sd_moments`: the gradient rows are S[g2] x (x, y, x^2/2,
    xy, y^2/2) and the Laplacian rows S[g4] (x^2, xy, y^2) x (same); 1-D: rows S[g2] x (x, x^2/2)
    and S[g4] x^2 (x, x^2/2)."""
    a_xx, a_xy, a_yy, a_xxx, a_xxy, a_xyy, a_yyy = moments[0:7]
    b_xxx, b_xxy, b_xyy, b_yyy, b_xxxx, b_xxxy, b_xxyy, b_xyyy, b_yyyy = moments[7:16]
    if d == 1:
        cmat[0, 0], cmat[0, 1] = a_xx, 0.5 * a_xxx
        cmat[1, 0], cmat[1, 1] = b_xxx, 0.5 * b_xxxx
        return
    cmat[0, 0], cmat[0, 1], cmat[0, 2], cmat[0, 3], cmat[0, 4] = a_xx, a_xy, 0.5 * a_xxx, a_xxy, 0.5 * a_xyy
    cmat[1, 0], cmat[1, 1], cmat[1, 2], cmat[1, 3], cmat[1, 4] = a_xy, a_yy, 0.5 * a_xxy, a_xyy, 0.5 * a_yyy
    cmat[2, 0], cmat[2, 1], cmat[2, 2], cmat[2, 3], cmat[2, 4] = b_xxx, b_xxy, 0.5 * b_xxxx, b_xxxy, 0.5 * b_xxyy
    cmat[3, 0], cmat[3, 1], cmat[3, 2], cmat[3, 3], cmat[3, 4] = b_xxy, b_xyy, 0.5 * b_xxxy, b_xxyy, 0.5 * b_xyyy
    cmat[4, 0], cmat[4, 1], cmat[4, 2], cmat[4, 3], cmat[4, 4] = b_xyy, b_yyy, 0.5 * b_xxyy, b_xyyy, 0.5 * b_yyyy


@nb.njit(cache=True)
def _sd_coefficients(inverse, d, first, second, coef):
    """Coefficients on the five test rows of ``q_first (+ q_second if second >= 0)`` with
    ``G = inverse``: ``coef[t(r)] = G[first, r] + G[second, r]``; 1-D test vectors sit in rows 0 and 2."""
    for t in range(5):
        coef[t] = 0.0
    for r in range(inverse.shape[0]):
        coef[r if d == 2 else 2 * r] = inverse[first, r] + (inverse[second, r] if second >= 0 else 0.0)


@nb.njit(**VECTOR)
def _emit_sd_row(data, base, count, coef, tests, scale):
    """Row ``base`` of an SD operator: ``a_k = (coef . t_k) scale``, the diagonal ``-sum_k a_k`` first."""
    c0, c1, c2, c3, c4 = coef[0], coef[1], coef[2], coef[3], coef[4]
    row = np.uint64(base + 1)
    for k in range(np.uint64(count)):
        data[row + k] = (c0 * tests[0, k] + c1 * tests[1, k] + c2 * tests[2, k] + c3 * tests[3, k]
                         + c4 * tests[4, k]) * scale
    data[base] = -_sum(data, base + 1, count)


@nb.njit(parallel=True, **VECTOR)
def smoothing_difference_kernel(positions, r_e, cells, op_indptr, op_indices, want_laplacian, want_gradient,
                                max_condition, laplacian, gradient, condition, status, blocks, width, lengths, used):
    """SD rows: per particle solve C q = b (Hwang's slides "Smoothing difference").

    C = sum_j t_j m_j^T and b = sum_j t_j (phi_j - phi_i), with the test vector
    t = (x g2, y g2, x^2 g4, xy g4, y^2 g4) and the Taylor moment m = (x, y, x^2/2, xy, y^2/2)
    (1-D: t = (x g2, x^2 g4), m = (x, x^2/2)), g2 = w/rho^2, g4 = w/rho^4. With G = C^-1 the
    coefficient of neighbour j in component k of q is (G t_j)_k: the gradient rows use k = x, y
    and the Laplacian row phi_xx + phi_yy.

    Layout: exact (``blocks`` empty), rows at ``op_indptr`` from the counting pass; or by blocks of
    ``CHUNK`` rows, block ``b`` filling ``blocks[b]:blocks[b + 1]`` row after row (``op_indptr[i]``
    and ``lengths[i]`` written here), its unused tail explicit zeros in its last row, and
    ``used[b]`` the entries it took, -1 if its rows did not fit (the caller then reassembles
    exactly); ``width`` sizes the neighbour buffers of the block layout.
    """
    n, d = positions.shape
    m = 2 if d == 1 else 5
    inv_r_e = 1.0 / r_e
    padded = blocks.size > 0
    width = width if padded else max_row_length(op_indptr)
    reach = reach_of(r_e, cells)
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = scan_buffers(reach, cells, width)
        buf_j, buf_x, buf_y = buffers[2], buffers[3], buffers[4]
        tests = np.empty((5, width))
        cmat = np.empty((m, m))
        inverse = np.empty((m, m))
        coef = np.empty(5)
        offset, limit = (blocks[ch], blocks[ch + 1]) if padded else (0, 0)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            count = gather_neighbours(i, positions, r_e, reach, cells, buffers, True, padded)
            base, offset = _row_base(i, count, blocks, op_indptr, lengths, offset, limit, width)
            if base < 0:
                used[ch] = -1
                break
            op_indices[base] = i
            row = np.uint64(base + 1)
            for k in range(np.uint64(count)):
                op_indices[row + k] = buf_j[k]
            if _sd_tests(buf_x, buf_y, count, inv_r_e, tests) < m:
                status[i] = STATUS_TOO_FEW_NEIGHBOURS
                condition[i] = np.inf
                continue
            _sd_moment_matrix(_sd_moments(buf_x, buf_y, count, inv_r_e, tests), d, cmat)
            kappa = sd_inverse_2d(cmat, inverse) if d == 2 else pivoted_inverse(cmat, inverse, 2)
            condition[i] = kappa
            if not kappa <= max_condition:
                status[i] = STATUS_ILL_CONDITIONED
                continue
            if want_laplacian:
                _sd_coefficients(inverse, d, 2 if d == 2 else 1, 4 if d == 2 else -1, coef)
                _emit_sd_row(laplacian, base, count, coef, tests, inv_r_e * inv_r_e)
            if want_gradient:
                for q in range(d):
                    _sd_coefficients(inverse, d, q, -1, coef)
                    _emit_sd_row(gradient[q], base, count, coef, tests, inv_r_e)
            status[i] = STATUS_OK
        if padded and used[ch] >= 0:
            _pad_block(op_indices, laplacian, gradient, want_laplacian, want_gradient, offset, limit,
                       min(n, (ch + 1) * CHUNK) - 1)
            used[ch] = offset - blocks[ch]
