"""Finite-volume reference solver for the lid-driven cavity (the seed's "FV" column, slide "Cavity flow").

Staggered (MAC) mesh of ``n x n`` cells on the unit square (the :class:`~partflow.mesh.PressureMesh` MPPM runs
on) with FV's own pressure solve (:class:`~partflow.fv.projection.MACProjection`, written apart from MPPM's).
Second-order central differences in conservative form for convection and diffusion, explicit Euler in
time, and the projection

    u* = u^n + dt [ -div(u u)^n + (1/Re) lap(u^n) ],
    lap p = (1/dt) div u*,      u^{n+1} = u* - dt grad p   (rho = 1).

No-slip walls and the lid ``u = 1`` at ``y = 1`` enter through ghost values
(``u_ghost = 2 u_wall - u_inside``). At steady state ``u^{n+1} = u^n`` and the discrete
steady Navier-Stokes equations hold exactly, independently of ``dt``.

History: ``(t, residual, Q)`` with the return flow ``Q`` of :func:`return_flow`.

Time step (reported): :func:`partflow.fv.mac.stable_time_step` with ``nu = 1/Re``,
``dt = min(cfl h / |u|max, 0.2 h^2 Re, Re^-1 / |u|^2max)``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from partflow.fv.mac import MACResult, central_momentum_rates, stable_time_step
from partflow.fv.projection import MACProjection
from partflow.mesh import PressureMesh
from partflow.validation import check_integer, check_real


class FVCavityResult(MACResult):
    """Final face velocities, pressure and the run's histories (``history`` rows: t, residual, Q)."""


def _extend(u: np.ndarray, v: np.ndarray, lid: float) -> tuple[np.ndarray, np.ndarray]:
    """Add ghost rows/columns: ``u`` gets a bottom and a top row, ``v`` a left and a right column."""
    u_ext = np.empty((u.shape[0], u.shape[1] + 2))
    u_ext[:, 1:-1] = u
    u_ext[:, 0] = -u[:, 0]
    u_ext[:, -1] = 2.0 * lid - u[:, -1]
    v_ext = np.empty((v.shape[0] + 2, v.shape[1]))
    v_ext[1:-1] = v
    v_ext[0] = -v[0]
    v_ext[-1] = -v[-1]
    return u_ext, v_ext


def return_flow(mesh: PressureMesh, u_face: np.ndarray) -> float:
    """Return flow of the primary vortex through the vertical centreline (Hwang's slide "Recirculation flow
    rate"): ``Q = int max(-u(x_c, y), 0) dy``, ``u(x_c, y)`` linear in x between the x-face columns
    beside ``x_c``, the midpoint rule over the cell rows."""
    centre = 0.5 * (mesh.lower[0] + mesh.upper[0])
    column = np.apply_along_axis(lambda values: np.interp(centre, mesh.x_faces(), values), 0, u_face)
    return float(np.maximum(-column, 0.0).sum() * mesh.dy)


def momentum_rates(u: np.ndarray, v: np.ndarray, h: float, reynolds: float,
                   lid: float) -> tuple[np.ndarray, np.ndarray]:
    """``-div(u u) + lap(u)/Re`` at interior u-faces ``(n-1, n)`` and v-faces ``(n, n-1)``."""
    u_ext, v_ext = _extend(u, v, lid)
    return central_momentum_rates(u, v, u_ext, v_ext, h, 1.0 / reynolds)


def solve_cavity_fv(n: int, reynolds: float, *, t_end: float = 100.0, steady_tolerance: float = 1e-6,
                    cfl: float = 0.5, lid_velocity: float = 1.0, history_every: int = 100,
                    callback: Callable[[float, float, float], None] | None = None) -> FVCavityResult:
    """Run the cavity from rest until ``max|u^{n+1} - u^n|/dt < steady_tolerance`` or ``t = t_end``.

    ``n``: cells per side (>= 4); ``reynolds = U L/nu > 0``; ``callback(t, dt, residual)`` is called
    every ``history_every`` steps (progress bars).
    """
    n = check_integer("n", n, minimum=4)
    reynolds = check_real("reynolds", reynolds, low=0.0, low_open=True)
    t_end = check_real("t_end", t_end, low=0.0, low_open=True)
    steady_tolerance = check_real("steady_tolerance", steady_tolerance, low=0.0, low_open=True)
    cfl = check_real("cfl", cfl, low=0.0, high=1.0, low_open=True)
    lid = check_real("lid_velocity", lid_velocity, low=0.0, low_open=True)
    history_every = check_integer("history_every", history_every, minimum=1)
    mesh = PressureMesh(n, n)
    projection = MACProjection(mesh)
    h = mesh.dx
    u = np.zeros((n + 1, n))
    v = np.zeros((n, n + 1))
    pressure = np.zeros((n, n))
    dt = stable_time_step(h, 1.0 / reynolds, lid, cfl)
    t, steps, residual = 0.0, 0, np.inf
    history: list[tuple[float, float, float]] = []
    while t < t_end - 1e-12 and residual >= steady_tolerance:
        dt = min(stable_time_step(h, 1.0 / reynolds, max(lid, np.abs(u).max(), np.abs(v).max()), cfl), t_end - t)
        rate_u, rate_v = momentum_rates(u, v, h, reynolds, lid)
        u_star, v_star = u.copy(), v.copy()
        u_star[1:-1] += dt * rate_u
        v_star[:, 1:-1] += dt * rate_v
        pressure, u_new, v_new = projection.project(u_star, v_star, dt)
        residual = max(np.abs(u_new - u).max(), np.abs(v_new - v).max()) / dt
        u, v = u_new, v_new
        t += dt
        steps += 1
        if steps % history_every == 0:
            history.append((t, residual, return_flow(mesh, u)))
            if callback is not None:
                callback(t, dt, residual)
    history.append((t, residual, return_flow(mesh, u)))
    return FVCavityResult(mesh=mesh, reynolds=reynolds, u_face=u, v_face=v, pressure=pressure, time=t,
                          steps=steps, dt=dt, steady=bool(residual < steady_tolerance),
                          residual=float(residual), history=history)
