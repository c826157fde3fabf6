"""Numba kernels of prescribed-velocity particle transport: the velocity fields, one explicit Runge-Kutta
step, and the advance of every particle along its path with the exit located on the box boundary.

Fields (``kind``; ``params`` a float array):

- ``UNIFORM``: ``u = params[0]``, ``v = params[1]``;
- ``ROTATION``: ``u = -omega (y - y_c)``, ``v = omega (x - x_c)`` with ``(x_c, y_c, omega) = params``;
- ``SMITH_HUTTON``: ``u = 2 y (1 - x^2)``, ``v = -2 x (1 - y^2)``.

An explicit Runge-Kutta step with tableau ``(a, b)`` (``s`` stages, ``a`` strictly lower triangular):
``k_i = u(x + dt sum_{j<i} a_ij k_j)``, ``x^{n+1} = x^n + dt sum_i b_i k_i``. A step that ends outside the
box ``[x0, x1] x [y0, y1]`` is repeated from the same start with a shorter step ``s`` found by bisection
(the largest ``s`` with the end inside, to ``dt 2^-60``), so the exit point has the local error of the
integrator: the path ends on the boundary and the particle leaves there.
"""

from __future__ import annotations

import numba as nb
import numpy as np

UNIFORM = 0
ROTATION = 1
SMITH_HUTTON = 2
#: Bisection halvings of the step that locates an exit (dt 2^-60 is below rounding).
BISECTIONS = 60


@nb.njit(cache=True)
def velocity(kind, params, x, y):
    """``(u, v)`` of field ``kind`` at ``(x, y)``."""
    if kind == UNIFORM:
        return params[0], params[1]
    if kind == ROTATION:
        return -params[2] * (y - params[1]), params[2] * (x - params[0])
    return 2.0 * y * (1.0 - x * x), -2.0 * x * (1.0 - y * y)


@nb.njit(cache=True)
def evaluate(kind, params, x, y, u, v):
    """``u[i], v[i] = velocity(x[i], y[i])`` for flat arrays."""
    for i in range(x.size):
        u[i], v[i] = velocity(kind, params, x[i], y[i])


@nb.njit(cache=True)
def rk_step(kind, params, a, b, x, y, dt, kx, ky):
    """One explicit Runge-Kutta step of size ``dt`` from ``(x, y)``; ``kx, ky`` are work arrays of ``b.size``."""
    for i in range(b.size):
        xi = x
        yi = y
        for j in range(i):
            xi += dt * a[i, j] * kx[j]
            yi += dt * a[i, j] * ky[j]
        kx[i], ky[i] = velocity(kind, params, xi, yi)
    xn = x
    yn = y
    for i in range(b.size):
        xn += dt * b[i] * kx[i]
        yn += dt * b[i] * ky[i]
    return xn, yn


@nb.njit(cache=True)
def margin(box, x, y):
    """Distance inside the box ``(x0, x1, y0, y1)`` (negative outside)."""
    return min(x - box[0], box[1] - x, y - box[2], box[3] - y)


@nb.njit(cache=True)
def advance(kind, params, a, b, box, dt, steps, x, y, exit_time):
    """Move every particle with ``exit_time < 0`` by ``steps`` steps of ``dt`` (in place); a particle whose
    step leaves the box stops on the boundary and gets ``exit_time`` = the time of its exit after the start
    of this call."""
    kx = np.empty(b.size)
    ky = np.empty(b.size)
    for p in range(x.size):
        if exit_time[p] >= 0.0:
            continue
        xp = x[p]
        yp = y[p]
        for k in range(steps):
            xn, yn = rk_step(kind, params, a, b, xp, yp, dt, kx, ky)
            if margin(box, xn, yn) < 0.0:
                low = 0.0
                high = dt
                for _ in range(BISECTIONS):
                    middle = 0.5 * (low + high)
                    xm, ym = rk_step(kind, params, a, b, xp, yp, middle, kx, ky)
                    if margin(box, xm, ym) >= 0.0:
                        low = middle
                    else:
                        high = middle
                xn, yn = rk_step(kind, params, a, b, xp, yp, high, kx, ky)
                exit_time[p] = k * dt + high
                xp = xn
                yp = yn
                break
            xp = xn
            yp = yn
        x[p] = xp
        y[p] = yp
