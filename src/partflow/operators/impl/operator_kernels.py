"""Numba kernels that assemble the particle-smoothing (PS) and smoothing-difference (SD) operators.

Each kernel gathers a particle's neighbours from the cell list into per-chunk buffers (one
scan of the candidate slices, memory in cell order) and writes the particle's CSR row: the
diagonal first, then the neighbours; at the offsets of a counting pass, or (block layout, for
:func:`partflow.operators.padded_laplacian`) one block of ``CHUNK`` rows after another in a region
sized by the caller, the region's unused tail stored as explicit zeros. Distances are scaled by
``re`` (rho = r/re, x = dx/re) so the SD moment matrix is O(1) whatever the particle spacing.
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
def _ps_weights(buf_x, buf_y, count, inv_re2, weights, coef):
    """``weights[k] = w = 1/rho - 1`` and ``coef[k] = w/rho^2`` (0 unless 0 < rho < 1); returns how
    many neighbours have 0 < rho < 1."""
    used = 0
    for k in range(count):
        rho2 = (buf_x[k] * buf_x[k] + buf_y[k] * buf_y[k]) * inv_re2
        inside = (rho2 > 0.0) & (rho2 < 1.0)
        inv_rho = 1.0 / np.sqrt(rho2 if inside else 1.0)
        w = inv_rho - 1.0
        used += inside
        weights[k] = w
        coef[k] = w * inv_rho * inv_rho
    return used


@nb.njit(parallel=True, **VECTOR)
def particle_smoothing_kernel(positions, re, cells, op_indptr, op_indices, want_laplacian, want_gradient,
                              laplacian, gradient, status, blocks, width, lengths, used):
    """PS rows (seed slide "Velocity Diffusion"), w = re/r - 1 for 0 < r < re:

    lap_i = 2d / sum_j w_ij * sum_j (phi_j - phi_i) w_ij / r_ij^2
    grad_i = d / sum_j w_ij * sum_j (phi_j - phi_i) (r_j - r_i) w_ij / r_ij^2

    Layout (exact or by blocks) as in :func:`smoothing_difference_kernel`.
    """
    n, d = positions.shape
    inv_re2 = 1.0 / (re * re)
    padded = blocks.size > 0
    width = width if padded else max_row_length(op_indptr)
    reach = reach_of(re, cells)
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = scan_buffers(reach, cells, width)
        buf_j, buf_x, buf_y = buffers[2], buffers[3], buffers[4]
        weights = np.empty(width)
        coef = np.empty(width)
        offset, limit = (blocks[ch], blocks[ch + 1]) if padded else (0, 0)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            count = gather_neighbours(i, positions, re, reach, cells, buffers, True, padded)
            base, offset = _row_base(i, count, blocks, op_indptr, lengths, offset, limit, width)
            if base < 0:
                used[ch] = -1
                break
            op_indices[base] = i
            row = np.uint64(base + 1)
            for k in range(np.uint64(count)):
                op_indices[row + k] = buf_j[k]
            if _ps_weights(buf_x, buf_y, count, inv_re2, weights, coef) == 0:
                status[i] = STATUS_TOO_FEW_NEIGHBOURS
                continue
            wsum = _sum(weights, 0, count)
            if want_laplacian:
                _emit_row(laplacian, base, count, coef, 2.0 * d / wsum * inv_re2, None)
            if want_gradient:
                for q in range(d):
                    _emit_row(gradient[q], base, count, coef, d / wsum * inv_re2, buf_x if q == 0 else buf_y)
            status[i] = STATUS_OK
        if padded and used[ch] >= 0:
            _pad_block(op_indices, laplacian, gradient, want_laplacian, want_gradient, offset, limit,
                       min(n, (ch + 1) * CHUNK) - 1)
            used[ch] = offset - blocks[ch]


@nb.njit(**VECTOR)
def _sd_tests(buf_x, buf_y, count, inv_re, tests):
    """Test vectors ``tests[:, k] = t_k = (x g2, y g2, x^2 g4, xy g4, y^2 g4)`` with x = dx/re,
    y = dy/re, rho = r/re, w = 1/rho - 1, g2 = w/rho^2, g4 = w/rho^4 (t = 0 unless 0 < rho < 1;
    1-D: y = 0, so rows 1, 3, 4 vanish); returns how many neighbours have 0 < rho < 1."""
    inv_re2 = inv_re * inv_re
    used = 0
    for k in range(count):
        rho2 = (buf_x[k] * buf_x[k] + buf_y[k] * buf_y[k]) * inv_re2
        inside = (rho2 > 0.0) & (rho2 < 1.0)
        used += inside
        x = buf_x[k] * inv_re
        y = buf_y[k] * inv_re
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
def _sd_moments(buf_x, buf_y, count, inv_re, tests):
    """The 16 weighted moments S[g](a, b) = sum_k g x^a y^b of one neighbourhood (seed slides
    "Smoothing difference") from its test vectors: g2 {xx, xy, yy, xxx, xxy, xyy, yyy} and
    g4 {xxx, xxy, xyy, yyy, xxxx, xxxy, xxyy, xyyy, yyyy}."""
    a_xx = a_xy = a_yy = a_xxx = a_xxy = a_xyy = a_yyy = 0.0
    b_xxx = b_xxy = b_xyy = b_yyy = b_xxxx = b_xxxy = b_xxyy = b_xyyy = b_yyyy = 0.0
    for k in range(count):
        x = buf_x[k] * inv_re
        y = buf_y[k] * inv_re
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


@nb.njit(cache=True, inline="always")
def _one_norm(a, m):
    """Largest column sum of |a| over the leading m x m block (NaN if ``a`` holds a NaN)."""
    norm = 0.0
    for c in range(m):
        col = 0.0
        for r in range(m):
            col += abs(a[r, c])
        if col > norm or np.isnan(col):
            norm = col
    return norm


@nb.njit(cache=True, inline="always")
def _invert_with_condition(a, inverse, m):
    """Gauss-Jordan inverse of the m x m matrix ``a`` (destroyed) with partial pivoting.

    Returns the 1-norm condition number ||a||_1 ||a^-1||_1, or inf if a pivot vanishes. Inlined
    where ``m`` is a literal, so the loops unroll; the columns of ``a`` up to the pivot are never
    read again, so they are not updated.
    """
    norm_a = _one_norm(a, m)
    for r in range(m):
        for c in range(m):
            inverse[r, c] = 1.0 if r == c else 0.0
    for c in range(m):
        p = c
        big = abs(a[c, c])
        for r in range(c + 1, m):
            if abs(a[r, c]) > big:
                big = abs(a[r, c])
                p = r
        if big <= 1e-300 or big < 1e-14 * norm_a:
            return np.inf
        if p != c:
            for k in range(m):
                a[c, k], a[p, k] = a[p, k], a[c, k]
                inverse[c, k], inverse[p, k] = inverse[p, k], inverse[c, k]
        piv = 1.0 / a[c, c]
        for k in range(c + 1, m):
            a[c, k] *= piv
        for k in range(m):
            inverse[c, k] *= piv
        for r in range(m):
            if r != c:
                f = a[r, c]
                if f != 0.0:
                    for k in range(c + 1, m):
                        a[r, k] -= f * a[c, k]
                    for k in range(m):
                        inverse[r, k] -= f * inverse[c, k]
    return norm_a * _one_norm(inverse, m)


#: Where :func:`_invert_2d` takes the block inverse: the gradient block A well conditioned,
#: ``trace(A)^2 / det(A) = kappa_2(A) + 2 + 1/kappa_2(A) <= GRADIENT_BLOCK_LIMIT``, so the Schur
#: complement is formed to about eps kappa_2(A) (nearly collinear neighbourhoods, where it is not,
#: go to the pivoted inverse), and the resulting 1-norm condition number of C at most
#: BLOCK_CONDITION_LIMIT. Particle clouds are far inside both: on the evolved n_h 34 step and 128^2
#: cavity clouds kappa_1(C) has median 5 and maximum 555.
GRADIENT_BLOCK_LIMIT = 100.0
BLOCK_CONDITION_LIMIT = 1e6


@nb.njit(cache=True, inline="always")
def _invert_2x2(a00, a01, a10, a11):
    """``(g00, g01, g10, g11, ok)``: the closed-form inverse of ``[[a00, a01], [a10, a11]]``; ``ok``
    False (and zeros) when its determinant is zero or not finite."""
    det = a00 * a11 - a01 * a10
    if not (det != 0.0 and np.isfinite(det)):
        return 0.0, 0.0, 0.0, 0.0, False
    inv = 1.0 / det
    return a11 * inv, -a01 * inv, -a10 * inv, a00 * inv, True


@nb.njit(cache=True)
def _invert_2d(c, g):
    """Inverse ``g`` of the 2-D SD matrix ``c = [[A, B], [E, D]]`` (5 x 5; A, the 2 x 2 gradient block
    ``S[g2](x, y) x (x, y)``, is symmetric positive definite unless every neighbour lies on one
    line through the particle) by the Schur complement ``S = D - E A^-1 B`` (3 x 3):

        G = [[A^-1 - W L, -W S^-1], [L, S^-1]],   W = A^-1 B,   L = -S^-1 E A^-1,

    with closed-form 2 x 2 and 3 x 3 (adjugate) inverses: no pivot search and no branches but the
    singularity tests, so the whole inverse stays in registers. Used within
    :data:`GRADIENT_BLOCK_LIMIT` and :data:`BLOCK_CONDITION_LIMIT`; elsewhere (and where S is singular
    or a result is not finite) ``g`` is the pivoted Gauss-Jordan inverse (``c`` is then destroyed).
    Returns the 1-norm condition number ||c||_1 ||g||_1, inf if a pivot vanishes."""
    trace = c[0, 0] + c[1, 1]
    p00, p01, p10, p11, ok = _invert_2x2(c[0, 0], c[0, 1], c[1, 0], c[1, 1])
    if not (ok and trace * trace <= GRADIENT_BLOCK_LIMIT * (c[0, 0] * c[1, 1] - c[0, 1] * c[1, 0])):
        return _invert_with_condition(c, g, 5)
    b00, b01, b02, b10, b11, b12 = c[0, 2], c[0, 3], c[0, 4], c[1, 2], c[1, 3], c[1, 4]
    e00, e01, e10, e11, e20, e21 = c[2, 0], c[2, 1], c[3, 0], c[3, 1], c[4, 0], c[4, 1]
    # W = A^-1 B (2 x 3) and V = E A^-1 (3 x 2)
    w00, w01, w02 = p00 * b00 + p01 * b10, p00 * b01 + p01 * b11, p00 * b02 + p01 * b12
    w10, w11, w12 = p10 * b00 + p11 * b10, p10 * b01 + p11 * b11, p10 * b02 + p11 * b12
    v00, v01 = e00 * p00 + e01 * p10, e00 * p01 + e01 * p11
    v10, v11 = e10 * p00 + e11 * p10, e10 * p01 + e11 * p11
    v20, v21 = e20 * p00 + e21 * p10, e20 * p01 + e21 * p11
    # S = D - E W
    s00 = c[2, 2] - (e00 * w00 + e01 * w10)
    s01 = c[2, 3] - (e00 * w01 + e01 * w11)
    s02 = c[2, 4] - (e00 * w02 + e01 * w12)
    s10 = c[3, 2] - (e10 * w00 + e11 * w10)
    s11 = c[3, 3] - (e10 * w01 + e11 * w11)
    s12 = c[3, 4] - (e10 * w02 + e11 * w12)
    s20 = c[4, 2] - (e20 * w00 + e21 * w10)
    s21 = c[4, 3] - (e20 * w01 + e21 * w11)
    s22 = c[4, 4] - (e20 * w02 + e21 * w12)
    # T = S^-1 by the adjugate
    k00, k01, k02 = s11 * s22 - s12 * s21, s02 * s21 - s01 * s22, s01 * s12 - s02 * s11
    k10, k11, k12 = s12 * s20 - s10 * s22, s00 * s22 - s02 * s20, s02 * s10 - s00 * s12
    k20, k21, k22 = s10 * s21 - s11 * s20, s01 * s20 - s00 * s21, s00 * s11 - s01 * s10
    det = s00 * k00 + s01 * k10 + s02 * k20
    if not (det != 0.0 and np.isfinite(det)):
        return _invert_with_condition(c, g, 5)
    inv = 1.0 / det
    t00, t01, t02 = k00 * inv, k01 * inv, k02 * inv
    t10, t11, t12 = k10 * inv, k11 * inv, k12 * inv
    t20, t21, t22 = k20 * inv, k21 * inv, k22 * inv
    # lower blocks: L = -T V, S^-1
    l00, l01 = -(t00 * v00 + t01 * v10 + t02 * v20), -(t00 * v01 + t01 * v11 + t02 * v21)
    l10, l11 = -(t10 * v00 + t11 * v10 + t12 * v20), -(t10 * v01 + t11 * v11 + t12 * v21)
    l20, l21 = -(t20 * v00 + t21 * v10 + t22 * v20), -(t20 * v01 + t21 * v11 + t22 * v21)
    g[2, 0], g[2, 1], g[2, 2], g[2, 3], g[2, 4] = l00, l01, t00, t01, t02
    g[3, 0], g[3, 1], g[3, 2], g[3, 3], g[3, 4] = l10, l11, t10, t11, t12
    g[4, 0], g[4, 1], g[4, 2], g[4, 3], g[4, 4] = l20, l21, t20, t21, t22
    # upper blocks: A^-1 - W L, -W T
    g[0, 0] = p00 - (w00 * l00 + w01 * l10 + w02 * l20)
    g[0, 1] = p01 - (w00 * l01 + w01 * l11 + w02 * l21)
    g[1, 0] = p10 - (w10 * l00 + w11 * l10 + w12 * l20)
    g[1, 1] = p11 - (w10 * l01 + w11 * l11 + w12 * l21)
    g[0, 2], g[0, 3], g[0, 4] = -(w00 * t00 + w01 * t10 + w02 * t20), -(w00 * t01 + w01 * t11 + w02 * t21), \
        -(w00 * t02 + w01 * t12 + w02 * t22)
    g[1, 2], g[1, 3], g[1, 4] = -(w10 * t00 + w11 * t10 + w12 * t20), -(w10 * t01 + w11 * t11 + w12 * t21), \
        -(w10 * t02 + w11 * t12 + w12 * t22)
    kappa = _one_norm(c, 5) * _one_norm(g, 5)
    return kappa if kappa <= BLOCK_CONDITION_LIMIT else _invert_with_condition(c, g, 5)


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
def smoothing_difference_kernel(positions, re, cells, op_indptr, op_indices, want_laplacian, want_gradient,
                                max_condition, laplacian, gradient, condition, status, blocks, width, lengths, used):
    """SD rows: per particle solve C q = b (seed slides "Smoothing difference").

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
    inv_re = 1.0 / re
    padded = blocks.size > 0
    width = width if padded else max_row_length(op_indptr)
    reach = reach_of(re, cells)
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = scan_buffers(reach, cells, width)
        buf_j, buf_x, buf_y = buffers[2], buffers[3], buffers[4]
        tests = np.empty((5, width))
        cmat = np.empty((m, m))
        inverse = np.empty((m, m))
        coef = np.empty(5)
        offset, limit = (blocks[ch], blocks[ch + 1]) if padded else (0, 0)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            count = gather_neighbours(i, positions, re, reach, cells, buffers, True, padded)
            base, offset = _row_base(i, count, blocks, op_indptr, lengths, offset, limit, width)
            if base < 0:
                used[ch] = -1
                break
            op_indices[base] = i
            row = np.uint64(base + 1)
            for k in range(np.uint64(count)):
                op_indices[row + k] = buf_j[k]
            if _sd_tests(buf_x, buf_y, count, inv_re, tests) < m:
                status[i] = STATUS_TOO_FEW_NEIGHBOURS
                condition[i] = np.inf
                continue
            _sd_moment_matrix(_sd_moments(buf_x, buf_y, count, inv_re, tests), d, cmat)
            kappa = _invert_2d(cmat, inverse) if d == 2 else _invert_with_condition(cmat, inverse, 2)
            condition[i] = kappa
            if not kappa <= max_condition:
                status[i] = STATUS_ILL_CONDITIONED
                continue
            if want_laplacian:
                _sd_coefficients(inverse, d, 2 if d == 2 else 1, 4 if d == 2 else -1, coef)
                _emit_sd_row(laplacian, base, count, coef, tests, inv_re * inv_re)
            if want_gradient:
                for q in range(d):
                    _sd_coefficients(inverse, d, q, -1, coef)
                    _emit_sd_row(gradient[q], base, count, coef, tests, inv_re)
            status[i] = STATUS_OK
        if padded and used[ch] >= 0:
            _pad_block(op_indices, laplacian, gradient, want_laplacian, want_gradient, offset, limit,
                       min(n, (ch + 1) * CHUNK) - 1)
            used[ch] = offset - blocks[ch]
