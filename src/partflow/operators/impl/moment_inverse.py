"""Inverse and 1-norm condition number of the small SD moment matrices (Hwang's slides "Smoothing
difference"): pivoted Gauss-Jordan for any size, and for the 5 x 5 matrix of 2-D the closed-form
Schur-complement inverse where it is as accurate (:data:`GRADIENT_BLOCK_LIMIT`,
:data:`BLOCK_CONDITION_LIMIT`), which takes a fraction of the time.
"""

from __future__ import annotations

import numba as nb
import numpy as np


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
def pivoted_inverse(a, inverse, m):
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


#: Where :func:`sd_inverse_2d` takes the block inverse: the gradient block A well conditioned,
#: ``trace(A)^2 / det(A) = kappa_2(A) + 2 + 1/kappa_2(A) <= GRADIENT_BLOCK_LIMIT``, so the Schur
#: complement is formed to about eps kappa_2(A) (nearly collinear neighbourhoods, where it is not,
#: go to the pivoted inverse), and the resulting 1-norm condition number of C at most
#: BLOCK_CONDITION_LIMIT. Particle clouds are far inside both: on the evolved n_h 34 step and 128^2
#: cavity clouds kappa_1(C) has median 5 and maximum 555.
GRADIENT_BLOCK_LIMIT = 100.0
BLOCK_CONDITION_LIMIT = 1e6


@nb.njit(cache=True)
def sd_inverse_2d(c, g):
    """Inverse ``g`` of the 2-D SD matrix ``c = [[A, B], [E, D]]`` (5 x 5; A, the 2 x 2 gradient block
    ``S[g2](x, y) x (x, y)``, is symmetric positive definite unless every neighbour lies on one
    line through the particle) by the Schur complement ``S = D - E A^-1 B`` (3 x 3):

        G = [[A^-1 - W L, -W S^-1], [L, S^-1]],   W = A^-1 B,   L = -S^-1 E A^-1,

    with closed-form 2 x 2 and 3 x 3 (adjugate) inverses: no pivot search and no branches but the
    singularity tests, so the whole inverse stays in registers. Used within
    :data:`GRADIENT_BLOCK_LIMIT` and :data:`BLOCK_CONDITION_LIMIT`; elsewhere (and where S is singular
    or a result is not finite) ``g`` is the pivoted Gauss-Jordan inverse (``c`` is then destroyed).
    Returns the 1-norm condition number ||c||_1 ||g||_1, inf if a pivot vanishes."""
    kappa = _block_inverse(c, g)
    return kappa if kappa <= BLOCK_CONDITION_LIMIT else pivoted_inverse(c, g, 5)


@nb.njit(cache=True, inline="always")
def _block_inverse(c, g):
    """The Schur-complement inverse of :func:`sd_inverse_2d` into ``g`` and its 1-norm condition
    number; NaN (``g`` unset) where A is outside :data:`GRADIENT_BLOCK_LIMIT` or S is singular."""
    a00, a01, a10, a11 = c[0, 0], c[0, 1], c[1, 0], c[1, 1]
    det_a = a00 * a11 - a01 * a10
    if not (det_a > 0.0 and (a00 + a11) ** 2 <= GRADIENT_BLOCK_LIMIT * det_a):
        return np.nan
    inv_a = 1.0 / det_a
    p00, p01, p10, p11 = a11 * inv_a, -a01 * inv_a, -a10 * inv_a, a00 * inv_a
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
        return np.nan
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
    return _one_norm(c, 5) * _one_norm(g, 5)
