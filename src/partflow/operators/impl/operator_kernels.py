"""Numba kernels that assemble the particle-smoothing (PS) and smoothing-difference (SD) operators.

Each kernel gathers a particle's neighbours from the cell list into per-chunk buffers (one
pass over the candidate cells, memory in cell order) and writes the particle's CSR row: the
diagonal first, then the neighbours. Distances are scaled by ``re`` (rho = r/re, x = dx/re)
so the SD moment matrix is O(1) whatever the particle spacing.
Status codes per particle: 0 ok, 1 too few neighbours, 2 singular or ill-conditioned SD matrix.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from partflow.operators.impl.neighbour_kernels import CHUNK, gather_neighbours, neighbour_buffers

STATUS_OK = 0
STATUS_TOO_FEW_NEIGHBOURS = 1
STATUS_ILL_CONDITIONED = 2


@nb.njit(cache=True)
def operator_indptr(indptr):
    """Row pointers of the operator matrices: each neighbour row plus its diagonal."""
    out = np.empty_like(indptr)
    for i in range(indptr.size):
        out[i] = indptr[i] + i
    return out


@nb.njit(cache=True, parallel=True)
def particle_smoothing_kernel(positions, re, lengths, periodic, cells_per_dim, cells, op_indptr, op_indices,
                              want_laplacian, want_gradient, laplacian, gradient, status):
    """PS rows (seed slide "Velocity Diffusion"), w = re/r - 1 for 0 < r < re:

    lap_i = 2d / sum_j w_ij * sum_j (phi_j - phi_i) w_ij / r_ij^2
    grad_i = d / sum_j w_ij * sum_j (phi_j - phi_i) (r_j - r_i) w_ij / r_ij^2
    """
    n, d = positions.shape
    inv_re = 1.0 / re
    re2 = re * re
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = neighbour_buffers(cells[4])
        buf_j, buf_x, buf_y, buf_r2 = buffers
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            count = gather_neighbours(i, positions, re2, lengths, periodic, cells_per_dim, cells, buffers)
            base = op_indptr[i]
            op_indices[base] = i
            wsum = 0.0
            used = 0
            for k in range(count):
                op_indices[base + 1 + k] = buf_j[k]
                rho2 = buf_r2[k] * inv_re * inv_re
                c = 0.0
                if rho2 > 0.0 and rho2 < 1.0:
                    inv_rho = 1.0 / np.sqrt(rho2)
                    w = inv_rho - 1.0
                    wsum += w
                    used += 1
                    c = w * inv_rho * inv_rho
                buf_r2[k] = c
            if used == 0:
                status[i] = STATUS_TOO_FEW_NEIGHBOURS
                continue
            if want_laplacian:
                scale = 2.0 * d / wsum * inv_re * inv_re
                diag = 0.0
                for k in range(count):
                    a = buf_r2[k] * scale
                    laplacian[base + 1 + k] = a
                    diag -= a
                laplacian[base] = diag
            if want_gradient:
                scale = d / wsum * inv_re * inv_re
                for q in range(d):
                    diag = 0.0
                    for k in range(count):
                        a = buf_r2[k] * scale * (buf_x[k] if q == 0 else buf_y[k])
                        gradient[q, base + 1 + k] = a
                        diag -= a
                    gradient[q, base] = diag
            status[i] = STATUS_OK


@nb.njit(cache=True)
def _sd_moment_matrix(moments, d, cmat):
    """Fill C from the weighted moments (seed slides "Smoothing difference").

    With g2 = w/rho^2, g4 = w/rho^4 and S[g](a, b) = sum_j g x^a y^b, the gradient rows are
    S[g2] x (x, y, x^2/2, xy, y^2/2) and the Laplacian rows S[g4] (x^2, xy, y^2) x (same).
    ``moments`` holds, 2-D: g2 {xx, xy, yy, xxx, xxy, xyy, yyy}, g4 {xxx, xxy, xyy, yyy, xxxx,
    xxxy, xxyy, xyyy, yyyy}; 1-D: g2 {xx, xxx}, g4 {xxx, xxxx}.
    """
    if d == 1:
        cmat[0, 0] = moments[0]
        cmat[0, 1] = 0.5 * moments[1]
        cmat[1, 0] = moments[2]
        cmat[1, 1] = 0.5 * moments[3]
        return
    a_xx, a_xy, a_yy, a_xxx, a_xxy, a_xyy, a_yyy = moments[0:7]
    b_xxx, b_xxy, b_xyy, b_yyy, b_xxxx, b_xxxy, b_xxyy, b_xyyy, b_yyyy = moments[7:16]
    cmat[0, 0], cmat[0, 1], cmat[0, 2], cmat[0, 3], cmat[0, 4] = a_xx, a_xy, 0.5 * a_xxx, a_xxy, 0.5 * a_xyy
    cmat[1, 0], cmat[1, 1], cmat[1, 2], cmat[1, 3], cmat[1, 4] = a_xy, a_yy, 0.5 * a_xxy, a_xyy, 0.5 * a_yyy
    cmat[2, 0], cmat[2, 1], cmat[2, 2], cmat[2, 3], cmat[2, 4] = b_xxx, b_xxy, 0.5 * b_xxxx, b_xxxy, 0.5 * b_xxyy
    cmat[3, 0], cmat[3, 1], cmat[3, 2], cmat[3, 3], cmat[3, 4] = b_xxy, b_xyy, 0.5 * b_xxxy, b_xxyy, 0.5 * b_xyyy
    cmat[4, 0], cmat[4, 1], cmat[4, 2], cmat[4, 3], cmat[4, 4] = b_xyy, b_yyy, 0.5 * b_xxyy, b_xyyy, 0.5 * b_yyyy


@nb.njit(cache=True, inline="always")
def _one_norm(a, m):
    """Largest column sum of |a| over the leading m x m block."""
    norm = 0.0
    for c in range(m):
        col = 0.0
        for r in range(m):
            col += abs(a[r, c])
        norm = max(norm, col)
    return norm


@nb.njit(cache=True)
def _invert_with_condition(a, inverse, m):
    """Gauss-Jordan inverse of the m x m matrix ``a`` (destroyed) with partial pivoting.

    Returns the 1-norm condition number ||a||_1 ||a^-1||_1, or inf if a pivot vanishes.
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
        for k in range(m):
            a[c, k] *= piv
            inverse[c, k] *= piv
        for r in range(m):
            if r != c:
                f = a[r, c]
                if f != 0.0:
                    for k in range(m):
                        a[r, k] -= f * a[c, k]
                        inverse[r, k] -= f * inverse[c, k]
    return norm_a * _one_norm(inverse, m)


@nb.njit(cache=True, inline="always")
def _row_dot(g, tbuf, k, m):
    """``g . t_k`` for the stored test vectors (written out for m = 2 and 5 so it unrolls)."""
    if m == 5:
        return g[0] * tbuf[0, k] + g[1] * tbuf[1, k] + g[2] * tbuf[2, k] + g[3] * tbuf[3, k] + g[4] * tbuf[4, k]
    return g[0] * tbuf[0, k] + g[1] * tbuf[1, k]


@nb.njit(cache=True, parallel=True)
def smoothing_difference_kernel(positions, re, lengths, periodic, cells_per_dim, cells, op_indptr, op_indices,
                                want_laplacian, want_gradient, max_condition,
                                laplacian, gradient, condition, status):
    """SD rows: per particle solve C q = b (seed slides "Smoothing difference").

    C = sum_j t_j m_j^T and b = sum_j t_j (phi_j - phi_i), with the test vector
    t = (x g2, y g2, x^2 g4, xy g4, y^2 g4) and the Taylor moment m = (x, y, x^2/2, xy, y^2/2)
    (1-D: t = (x g2, x^2 g4), m = (x, x^2/2)), g2 = w/rho^2, g4 = w/rho^4. With G = C^-1 the
    coefficient of neighbour j in component k of q is (G t_j)_k: the gradient rows use k = x, y
    and the Laplacian row phi_xx + phi_yy.
    """
    n, d = positions.shape
    m = 2 if d == 1 else 5
    lap_first = 1 if d == 1 else 2
    inv_re = 1.0 / re
    inv_re2 = inv_re * inv_re
    re2 = re * re
    for ch in nb.prange((n + CHUNK - 1) // CHUNK):
        buffers = neighbour_buffers(cells[4])
        buf_j, buf_x, buf_y, buf_r2 = buffers
        tbuf = np.empty((m, cells[4]))
        moments = np.empty(16)
        cmat = np.empty((m, m))
        inverse = np.empty((m, m))
        glap = np.empty(m)
        for i in range(ch * CHUNK, min(n, (ch + 1) * CHUNK)):
            count = gather_neighbours(i, positions, re2, lengths, periodic, cells_per_dim, cells, buffers)
            base = op_indptr[i]
            op_indices[base] = i
            # The 16 moments live in scalars so that they stay in registers.
            a_xx = a_xy = a_yy = a_xxx = a_xxy = a_xyy = a_yyy = 0.0
            b_xxx = b_xxy = b_xyy = b_yyy = b_xxxx = b_xxxy = b_xxyy = b_xyyy = b_yyyy = 0.0
            used = 0
            for k in range(count):
                op_indices[base + 1 + k] = buf_j[k]
                rho2 = buf_r2[k] * inv_re2
                if not (rho2 > 0.0 and rho2 < 1.0):
                    for r in range(m):
                        tbuf[r, k] = 0.0
                    continue
                used += 1
                x = buf_x[k] * inv_re
                y = buf_y[k] * inv_re
                inv_rho = 1.0 / np.sqrt(rho2)
                inv_rho2 = inv_rho * inv_rho
                g2 = (inv_rho - 1.0) * inv_rho2
                g4 = g2 * inv_rho2
                g2x = g2 * x
                g4xx = g4 * x * x
                a_xx += g2x * x
                a_xxx += g2x * x * x
                b_xxx += g4xx * x
                b_xxxx += g4xx * x * x
                tbuf[0, k] = g2x
                if d == 1:
                    tbuf[1, k] = g4xx
                    continue
                g2y = g2 * y
                g4xy = g4 * x * y
                g4yy = g4 * y * y
                tbuf[1, k] = g2y
                tbuf[2, k] = g4xx
                tbuf[3, k] = g4xy
                tbuf[4, k] = g4yy
                a_xy += g2x * y
                a_yy += g2y * y
                a_xxy += g2x * x * y
                a_xyy += g2y * y * x
                a_yyy += g2y * y * y
                b_xxy += g4xx * y
                b_xyy += g4yy * x
                b_yyy += g4yy * y
                b_xxxy += g4xx * x * y
                b_xxyy += g4xx * y * y
                b_xyyy += g4yy * x * y
                b_yyyy += g4yy * y * y
            if used < m:
                status[i] = STATUS_TOO_FEW_NEIGHBOURS
                condition[i] = np.inf
                continue
            if d == 1:
                moments[0], moments[1], moments[2], moments[3] = a_xx, a_xxx, b_xxx, b_xxxx
            else:
                moments[0], moments[1], moments[2], moments[3] = a_xx, a_xy, a_yy, a_xxx
                moments[4], moments[5], moments[6], moments[7] = a_xxy, a_xyy, a_yyy, b_xxx
                moments[8], moments[9], moments[10], moments[11] = b_xxy, b_xyy, b_yyy, b_xxxx
                moments[12], moments[13], moments[14], moments[15] = b_xxxy, b_xxyy, b_xyyy, b_yyyy
            _sd_moment_matrix(moments, d, cmat)
            kappa = _invert_with_condition(cmat, inverse, m)
            condition[i] = kappa
            if not kappa <= max_condition:
                status[i] = STATUS_ILL_CONDITIONED
                continue
            for r in range(m):
                glap[r] = inverse[lap_first, r] + (inverse[4, r] if d == 2 else 0.0)
            if want_laplacian:
                diag = 0.0
                for k in range(count):
                    a = _row_dot(glap, tbuf, k, m) * inv_re2
                    laplacian[base + 1 + k] = a
                    diag -= a
                laplacian[base] = diag
            if want_gradient:
                for q in range(d):
                    diag = 0.0
                    for k in range(count):
                        a = _row_dot(inverse[q], tbuf, k, m) * inv_re
                        gradient[q, base + 1 + k] = a
                        diag -= a
                    gradient[q, base] = diag
            status[i] = STATUS_OK
