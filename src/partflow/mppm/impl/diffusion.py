"""Numba kernels of the MPPM intermediate (diffusion) step on an assembled CSR Laplacian.

Rows ``0..nf-1`` of the Laplacian belong to fluid particles, columns ``nf..`` to wall particles.
Written without BLAS so that OpenBLAS threads never compete with numba's thread pool.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, parallel=True)
def explicit_diffusion(indptr, indices, data, nf, values, a, out):
    """``out_i = u_i + a sum_j L_ij u_j`` for the fluid rows (``values`` holds fluid then wall rows)."""
    for i in nb.prange(nf):
        s0 = 0.0
        s1 = 0.0
        for s in range(indptr[i], indptr[i + 1]):
            j = indices[s]
            s0 += data[s] * values[j, 0]
            s1 += data[s] * values[j, 1]
        out[i, 0] = values[i, 0] + a * s0
        out[i, 1] = values[i, 1] + a * s1


@nb.njit(cache=True)
def _apply(indptr, indices, data, nf, a, x, out):
    """``out = (I - a L_ff) x`` (serial: called once or twice per iteration, where a parallel region's
    start-up and a descheduled thread on a shared machine cost more than the loop)."""
    for i in range(nf):
        acc = 0.0
        for s in range(indptr[i], indptr[i + 1]):
            j = indices[s]
            if j < nf:
                acc += data[s] * x[j]
        out[i] = x[i] - a * acc


@nb.njit(cache=True)
def _dot(x, y):
    acc = 0.0
    for i in range(x.size):
        acc += x[i] * y[i]
    return acc


@nb.njit(cache=True)
def _bicgstab(indptr, indices, data, nf, a, diag_inv, b, x, rtol, maxiter):
    """Jacobi-preconditioned BiCGSTAB for ``(I - a L_ff) x = b``; returns iterations (-1: no convergence)."""
    r = np.empty(nf)
    _apply(indptr, indices, data, nf, a, x, r)
    for i in range(nf):
        r[i] = b[i] - r[i]
    tol = rtol * max(np.sqrt(_dot(b, b)), 1e-300)
    if np.sqrt(_dot(r, r)) <= tol:
        return 0
    r_hat = r.copy()
    p = np.zeros(nf)
    v = np.zeros(nf)
    y = np.empty(nf)
    z = np.empty(nf)
    t = np.empty(nf)
    rho = 1.0
    alpha = 1.0
    omega = 1.0
    for it in range(1, maxiter + 1):
        rho_new = _dot(r_hat, r)
        if rho_new == 0.0:
            return -1
        beta = (rho_new / rho) * (alpha / omega)
        for i in range(nf):
            p[i] = r[i] + beta * (p[i] - omega * v[i])
            y[i] = diag_inv[i] * p[i]
        _apply(indptr, indices, data, nf, a, y, v)
        alpha = rho_new / _dot(r_hat, v)
        for i in range(nf):
            x[i] += alpha * y[i]
            r[i] -= alpha * v[i]
        if np.sqrt(_dot(r, r)) <= tol:
            return it
        for i in range(nf):
            z[i] = diag_inv[i] * r[i]
        _apply(indptr, indices, data, nf, a, z, t)
        tt = _dot(t, t)
        omega = _dot(t, r) / tt if tt > 0.0 else 0.0
        for i in range(nf):
            x[i] += omega * z[i]
            r[i] -= omega * t[i]
        if np.sqrt(_dot(r, r)) <= tol:
            return it
        if omega == 0.0:
            return -1
        rho = rho_new
    return -1


@nb.njit(cache=True)
def implicit_diffusion(indptr, indices, data, nf, values, a, rtol, maxiter, out):
    """Solve ``(I - a L_ff) u* = u + a L_fw u_w`` per component (``out`` holds the initial guess u).

    Returns the largest iteration count over the two components (-1 if one did not converge).
    """
    diag_inv = np.empty(nf)
    for i in range(nf):
        d = 1.0
        for s in range(indptr[i], indptr[i + 1]):
            if indices[s] == i:
                d -= a * data[s]
        diag_inv[i] = 1.0 / d
    worst = 0
    for k in range(2):
        b = np.empty(nf)
        for i in range(nf):
            acc = 0.0
            for s in range(indptr[i], indptr[i + 1]):
                j = indices[s]
                if j >= nf:
                    acc += data[s] * values[j, k]
            b[i] = values[i, k] + a * acc
        x = out[:, k].copy()
        its = _bicgstab(indptr, indices, data, nf, a, diag_inv, b, x, rtol, maxiter)
        out[:, k] = x
        if its < 0:
            return -1
        worst = max(worst, its)
    return worst
