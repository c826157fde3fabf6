"""Numba kernels of the MPPM intermediate (diffusion) step on an assembled CSR Laplacian.

Rows ``0..nf-1`` of the Laplacian belong to fluid particles, columns ``nf..`` to wall particles.
Row ``i`` is ``starts[i]:ends[i]`` (``indptr[:-1]`` and ``indptr[1:]`` of a CSR matrix; the row ends
of the real entries for the block-padded matrix of :func:`partflow.operators.padded_laplacian`, so
its padding is never read).
Written without BLAS so that OpenBLAS threads never compete with numba's thread pool; positions in a
CSR row are unsigned, which spares numba's negative-index wrap-around on each access. Every sum
has a fixed order (explicit partial sums, or a reassociated loop that only loads), so a run is
reproducible bit for bit however the arrays are placed in memory.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, parallel=True)
def explicit_diffusion(starts, ends, indices, data, nf, values, a, out):
    """``out_i = u_i + a sum_j L_ij u_j`` for the fluid rows (``values`` holds fluid then wall rows)."""
    for i in nb.prange(nf):
        s0 = 0.0
        s1 = 0.0
        for s in range(np.uint64(starts[i]), np.uint64(ends[i])):
            j = indices[s]
            s0 += data[s] * values[j, 0]
            s1 += data[s] * values[j, 1]
        out[i, 0] = values[i, 0] + a * s0
        out[i, 1] = values[i, 1] + a * s1


@nb.njit(cache=True, inline="always")
def _row_dots(starts, ends, indices, data, i, x):
    """``(sum_s L_is x[0, j], sum_s L_is x[1, j])`` over row ``i`` (``x`` zero beyond the fluid rows):
    the row is read once for both components, each summed in four interleaved partial sums (a
    30-term row is bound by the latency of the additions). Unsigned positions spare numba's
    negative-index wrap-around on every load."""
    one = np.uint64(1)
    end = np.uint64(ends[i])
    s = np.uint64(starts[i])
    a0 = a1 = a2 = a3 = 0.0
    b0 = b1 = b2 = b3 = 0.0
    while s + np.uint64(4) <= end:
        d0, j0 = data[s], np.uint64(indices[s])
        d1, j1 = data[s + one], np.uint64(indices[s + one])
        d2, j2 = data[s + np.uint64(2)], np.uint64(indices[s + np.uint64(2)])
        d3, j3 = data[s + np.uint64(3)], np.uint64(indices[s + np.uint64(3)])
        a0 += d0 * x[0, j0]
        a1 += d1 * x[0, j1]
        a2 += d2 * x[0, j2]
        a3 += d3 * x[0, j3]
        b0 += d0 * x[1, j0]
        b1 += d1 * x[1, j1]
        b2 += d2 * x[1, j2]
        b3 += d3 * x[1, j3]
        s += np.uint64(4)
    while s < end:
        j0 = np.uint64(indices[s])
        a0 += data[s] * x[0, j0]
        b0 += data[s] * x[1, j0]
        s += one
    return (a0 + a1) + (a2 + a3), (b0 + b1) + (b2 + b3)


@nb.njit(cache=True, inline="always")
def _apply_row(starts, ends, indices, data, i, a, x, out):
    """Row ``i`` of ``out[k] = (I - a L_ff) x[k]`` for both components (``x`` zero beyond the fluid rows)."""
    s0, s1 = _row_dots(starts, ends, indices, data, i, x)
    out[0, i] = x[0, i] - a * s0
    out[1, i] = x[1, i] - a * s1


@nb.njit(cache=True, parallel=True)
def _apply(starts, ends, indices, data, nf, a, x, out):
    """``out[k] = (I - a L_ff) x[k]`` for both components of ``x`` (``(2, n)``, wall entries zero).

    Rows in parallel, the row read once for both components; each row's sum has a fixed order, so
    the result does not depend on the thread count."""
    for i in nb.prange(nf):
        _apply_row(starts, ends, indices, data, i, a, x, out)


@nb.njit(cache=True, error_model="numpy", fastmath={"reassoc"})
def _dot(x, y):
    """``x . y`` in SIMD lanes (a loop that only loads, so the reassociated sum is reproducible)."""
    acc = 0.0
    for i in range(x.size):
        acc += x[i] * y[i]
    return acc


@nb.njit(cache=True)
def _start(k, b, r, rtol, tol, rho_new, active, iterations):
    """Component ``k``: ``r = b - A x`` (``r`` holds ``A x``), its norm and the stopping tolerance."""
    rr = 0.0
    bb = 0.0
    for i in range(r.shape[1]):
        r[k, i] = b[k, i] - r[k, i]
        rr += r[k, i] * r[k, i]
        bb += b[k, i] * b[k, i]
    tol[k] = rtol * max(np.sqrt(bb), 1e-300)
    rho_new[k] = rr
    iterations[k] = 0
    active[k] = np.sqrt(rr) > tol[k]


@nb.njit(cache=True)
def _direction(k, diag_inv, r, p, v, y, rho, rho_new, alpha, omega, active, iterations):
    """Component ``k``: the search direction ``p = r + beta (p - omega v)`` and ``y = M^-1 p``."""
    if active[k] and not (rho_new[k] != 0.0 and np.isfinite(rho_new[k])):
        active[k] = False
        iterations[k] = -1
    if not active[k]:
        return
    beta = (rho_new[k] / rho[k]) * (alpha[k] / omega[k])
    for i in range(r.shape[1]):
        p[k, i] = r[k, i] + beta * (p[k, i] - omega[k] * v[k, i])
        y[k, i] = diag_inv[i] * p[k, i]


@nb.njit(cache=True)
def _half_step(k, it, diag_inv, r_hat, r, v, x, y, z, tol, rho_new, alpha, active, iterations):
    """Component ``k``: ``x += alpha y``, ``r -= alpha v`` (``v = A y``); stop or ``z = M^-1 r``."""
    if not active[k]:
        return
    denominator = _dot(r_hat[k], v[k])
    if denominator == 0.0 or not np.isfinite(denominator):  # breakdown (or a non-finite operator)
        active[k] = False
        iterations[k] = -1
        return
    alpha[k] = rho_new[k] / denominator
    rr = 0.0
    for i in range(r.shape[1]):
        x[k, i] += alpha[k] * y[k, i]
        r[k, i] -= alpha[k] * v[k, i]
        rr += r[k, i] * r[k, i]
    if np.sqrt(rr) <= tol[k]:
        active[k] = False
        iterations[k] = it
        return
    for i in range(r.shape[1]):
        z[k, i] = diag_inv[i] * r[k, i]


@nb.njit(cache=True)
def _full_step(k, it, r_hat, r, t, x, z, tol, rho, rho_new, omega, active, iterations):
    """Component ``k``: ``omega = (t.r)/(t.t)`` (``t = A z``), ``x += omega z``, ``r -= omega t``; stop?"""
    if not active[k]:
        return
    tt = 0.0
    tr = 0.0
    for i in range(r.shape[1]):
        tt += t[k, i] * t[k, i]
        tr += t[k, i] * r[k, i]
    omega[k] = tr / tt if tt > 0.0 else 0.0
    rr = 0.0
    rho[k] = rho_new[k]
    rn = 0.0
    for i in range(r.shape[1]):
        x[k, i] += omega[k] * z[k, i]
        r[k, i] -= omega[k] * t[k, i]
        rr += r[k, i] * r[k, i]
        rn += r_hat[k, i] * r[k, i]
    rho_new[k] = rn
    if np.sqrt(rr) <= tol[k]:
        active[k] = False
        iterations[k] = it
    elif omega[k] == 0.0:
        active[k] = False
        iterations[k] = -1


#: Fluid rows from which the two components' vector updates run on two threads: below it, waking a
#: thread for each of the three updates of an iteration costs more than it saves (a 32^2 cavity step,
#: 1 000 particles, took 20 % longer side by side; a 128^2 one, 17 000 particles, 0.8 ms less).
PARALLEL_ROWS = 4096


@nb.njit(cache=True, inline="always")
def _phase(which, k, it, b, rtol, diag_inv, r_hat, r, p, v, t, x, y, z, tol, rho, rho_new, alpha, omega, active,
           iterations):
    """Phase ``which`` of component ``k``: 0 start, 1 direction, 2 half step, 3 full step."""
    if which == 0:
        _start(k, b, r, rtol, tol, rho_new, active, iterations)
    elif which == 1:
        _direction(k, diag_inv, r, p, v, y, rho, rho_new, alpha, omega, active, iterations)
    elif which == 2:
        _half_step(k, it, diag_inv, r_hat, r, v, x, y, z, tol, rho_new, alpha, active, iterations)
    else:
        _full_step(k, it, r_hat, r, t, x, z, tol, rho, rho_new, omega, active, iterations)


@nb.njit(cache=True, parallel=True)
def _components(which, side_by_side, it, b, rtol, diag_inv, r_hat, r, p, v, t, x, y, z, tol, rho, rho_new, alpha,
                omega, active, iterations):
    """:func:`_phase` ``which`` of both components: side by side on two threads, or one after the other."""
    if side_by_side:
        for k in nb.prange(2):
            _phase(which, k, it, b, rtol, diag_inv, r_hat, r, p, v, t, x, y, z, tol, rho, rho_new, alpha, omega,
                   active, iterations)
    else:
        for k in range(2):
            _phase(which, k, it, b, rtol, diag_inv, r_hat, r, p, v, t, x, y, z, tol, rho, rho_new, alpha, omega,
                   active, iterations)


@nb.njit(cache=True)
def _bicgstab(starts, ends, indices, data, nf, a, diag_inv, b, x, y, r, rtol, maxiter, iterations):
    """Jacobi-preconditioned BiCGSTAB for ``(I - a L_ff) x[k] = b[k]``, both components in lockstep,
    from ``r = (I - a L_ff) x`` (``y``: ``x`` padded with zero wall entries, as :func:`_setup` leaves them).

    Each component keeps its own scalars and stops on its own (``iterations[k]``: its iteration
    count, -1 if it did not converge); its arithmetic is that of a solo solve, and from
    :data:`PARALLEL_ROWS` rows its vector updates (whose sums keep their order) run on their own
    thread, the two components side by side. The vector updates carry the dot products that follow
    them; the preconditioned vectors y, z have length n with zero wall entries, so the mat-vec needs
    no test for wall columns.
    """
    n = starts.size
    z = np.zeros((2, n))
    p = np.zeros((2, nf))
    v = np.zeros((2, nf))
    t = np.empty((2, nf))
    tol = np.empty(2)
    rho = np.ones(2)
    alpha = np.ones(2)
    omega = np.ones(2)
    rho_new = np.empty(2)
    active = np.ones(2, dtype=np.bool_)
    side_by_side = nf >= PARALLEL_ROWS
    state = (b, rtol, diag_inv)
    _components(0, side_by_side, 0, *state, r, r, p, v, t, x, y, z, tol, rho, rho_new, alpha, omega, active,
                iterations)
    r_hat = r.copy()
    for it in range(1, maxiter + 1):
        for which, product, result in ((1, y, v), (2, z, t)):
            _components(which, side_by_side, it, *state, r_hat, r, p, v, t, x, y, z, tol, rho, rho_new, alpha, omega,
                        active, iterations)
            if not active.any():
                return
            _apply(starts, ends, indices, data, nf, a, product, result)
        _components(3, side_by_side, it, *state, r_hat, r, p, v, t, x, y, z, tol, rho, rho_new, alpha, omega, active,
                    iterations)
    for k in range(2):
        if active[k]:
            iterations[k] = -1


@nb.njit(cache=True, parallel=True)
def _setup(starts, ends, indices, data, nf, values, a, y):
    """One pass over the fluid rows (in parallel; each row's sums keep their order):
    ``1 / (1 - a L_ii)``, the right-hand sides ``b_k = u_k + a L_fw u_w,k`` of both components
    (rows of ``b``) and ``(I - a L_ff) y_k`` for the initial guess ``y`` (``(2, n)``, zero wall
    entries), each row read from memory once for all three."""
    diag_inv = np.empty(nf)
    b = np.empty((2, nf))
    product = np.empty((2, nf))
    for i in nb.prange(nf):
        d = 1.0
        acc0 = 0.0
        acc1 = 0.0
        for s in range(np.uint64(starts[i]), np.uint64(ends[i])):
            j = indices[s]
            if j == i:
                d -= a * data[s]
            elif j >= nf:
                acc0 += data[s] * values[j, 0]
                acc1 += data[s] * values[j, 1]
        diag_inv[i] = 1.0 / d
        b[0, i] = values[i, 0] + a * acc0
        b[1, i] = values[i, 1] + a * acc1
        _apply_row(starts, ends, indices, data, i, a, y, product)
    return diag_inv, b, product


@nb.njit(cache=True)
def implicit_diffusion(starts, ends, indices, data, nf, values, a, rtol, maxiter, out):
    """Semi-implicit intermediate step (Hwang's slide "Projection method", step 1, with ``a = dt nu``):
    solve ``(I - a L_ff) u* = u + a L_fw u_w`` for both components (``out`` holds the initial
    guess u and receives u*) by BiCGSTAB to the relative residual ``rtol``.

    Returns the larger iteration count of the two components (-1 if one broke down, a zero or
    non-finite ``r_hat . v`` or ``rho``, or did not converge).
    """
    x = np.ascontiguousarray(out.T)
    y = np.zeros((2, starts.size))
    y[:, :nf] = x
    diag_inv, b, r = _setup(starts, ends, indices, data, nf, values, a, y)
    iterations = np.empty(2, dtype=np.int64)
    _bicgstab(starts, ends, indices, data, nf, a, diag_inv, b, x, y, r, rtol, maxiter, iterations)
    out[:, :] = x.T
    return -1 if iterations.min() < 0 else iterations.max()


@nb.njit(cache=True)
def max_row_abs_sum(starts, ends, data, rows):
    """``max_i sum_j |L_ij|`` over the first ``rows`` rows (rows summed in order)."""
    largest = 0.0
    for i in range(rows):
        acc = 0.0
        for s in range(np.uint64(starts[i]), np.uint64(ends[i])):
            acc += abs(data[s])
        largest = max(largest, acc)
    return largest
