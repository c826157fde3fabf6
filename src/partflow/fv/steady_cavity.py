"""Steady lid-driven cavity by Newton's method: the independent reference (Hwang's slide "Cavity flow").

Second-order finite differences of the stream-function form of the steady Navier-Stokes equations,
shared with none of the time-marching solvers (no pressure, no projection, no MPPM part):

    nu lap^2 psi - psi_y (lap psi)_x + psi_x (lap psi)_y = f,     u = psi_y,  v = -psi_x,

(the vorticity transport ``u w_x + v w_y = nu lap w`` with ``w = -lap psi``) on the nodes
``(i h, j h)``, ``h = 1/n``, of the unit square, with the 5-point Laplacian applied twice and
central first differences. Walls: ``psi = 0``; the normal derivative enters through ghost nodes,
``psi_ghost = psi_mirror`` on the no-slip walls and ``psi(x, 1 + h) = psi(x, 1 - h) + 2 h U(x)``
on the lid ``y = 1`` moving with ``U(x)`` (so the wall vorticity is Thom's ``w = -2 psi_1 / h^2``
and ``-2 (psi_1 + h U) / h^2``); the corner nodes never enter. The unknowns are ``psi`` at the
``(n - 1)^2`` interior nodes.

The nonlinear system ``R(psi) = 0`` is solved by Newton's method with the exact sparse Jacobian,
a sparse direct solve (SuperLU) per step and step halving when the residual grows. Higher
Reynolds numbers are reached by continuation from a lower-Re solution (:func:`continue_in_reynolds`),
finer meshes from a coarse solution interpolated bicubically (:func:`prolong`).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.interpolate import CubicSpline, RectBivariateSpline

from partflow.errors import PartflowError
from partflow.validation import check_finite_array, check_integer, check_real

#: A lid speed (constant) or a profile ``U(x)``.
Lid = float | Callable[[np.ndarray], np.ndarray]
#: A body force ``f(x, y)`` of the stream-function equation (for manufactured solutions).
Forcing = Callable[[np.ndarray, np.ndarray], np.ndarray]


class NewtonDivergenceError(PartflowError):
    """Newton's method did not reach the tolerance (the last relative residual is ``residual``)."""

    def __init__(self, message: str, *, residual: float) -> None:
        super().__init__(message)
        self.residual = residual


@dataclass(frozen=True)
class SteadyCavityResult:
    """Nodal stream function ``psi[i, j]`` at ``(i h, j h)`` (walls included) of a converged solve.

    ``residual`` is the final relative residual (see :func:`_residual`),
    ``newton_steps`` the Newton steps taken and ``seconds`` their wall time.
    """

    n: int
    reynolds: float
    psi: np.ndarray
    lid_speed_at_centre: float
    residual: float
    newton_steps: int
    seconds: float

    @property
    def spacing(self) -> float:
        return 1.0 / self.n

    def centreline_u(self, y: np.ndarray) -> np.ndarray:
        """``u(0.5, y) = psi_y`` (central differences at the nodes, cubic spline between them)."""
        column = self.psi[self.n // 2]
        nodal = np.r_[0.0, (column[2:] - column[:-2]) / (2.0 * self.spacing), self.lid_speed_at_centre]
        return CubicSpline(np.linspace(0.0, 1.0, self.n + 1), nodal)(np.asarray(y, dtype=float))

    def centreline_v(self, x: np.ndarray) -> np.ndarray:
        """``v(x, 0.5) = -psi_x`` (central differences at the nodes, cubic spline between them)."""
        row = self.psi[:, self.n // 2]
        nodal = np.r_[0.0, -(row[2:] - row[:-2]) / (2.0 * self.spacing), 0.0]
        return CubicSpline(np.linspace(0.0, 1.0, self.n + 1), nodal)(np.asarray(x, dtype=float))


@dataclass(frozen=True)
class _Operators:
    """Sparse operators on the interior unknowns ``psi``, built once per mesh. ``lap psi`` at every node
    is ``W psi + w0`` (ghosts eliminated, ``w0`` the lid's shift); at the interior nodes ``lap_w``,
    ``dx_w``, ``dy_w`` are the 5-point Laplacian and the central x/y differences of ``W`` (so
    ``lap^2 psi = lap_w psi + w0_lap`` and so on), ``dx_p``/``dy_p`` the central differences of ``psi``
    itself, and ``lap_w_abs`` holds ``|lap_w|`` (the scale of the residual)."""

    n: int
    lap_w: sp.csr_matrix
    lap_w_abs: sp.csr_matrix
    dx_w: sp.csr_matrix
    dy_w: sp.csr_matrix
    dx_p: sp.csr_matrix
    dy_p: sp.csr_matrix
    w0_lap: np.ndarray
    w0_dx: np.ndarray
    w0_dy: np.ndarray


def _node_index(n: int) -> np.ndarray:
    """Unknown number of each node ``[i, j]`` (``-1`` on the walls)."""
    index = -np.ones((n + 1, n + 1), dtype=np.int64)
    index[1:-1, 1:-1] = np.arange((n - 1) ** 2).reshape(n - 1, n - 1)
    return index


def _ghost_map(n: int, lid_profile: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
    """``lap psi`` at every node as ``W psi + w0``: sum of the four neighbours (ghosts mirrored, the
    lid ghost shifted by ``2 h U``) minus four times the node, over ``h^2``. Corner rows stay zero."""
    h = 1.0 / n
    index = _node_index(n)
    nodes = (n + 1) ** 2
    rows, cols, vals = [], [], []
    w0 = np.zeros(nodes)
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    corner = ((i == 0) | (i == n)) & ((j == 0) | (j == n))
    centre = (~corner).ravel()
    node_number = (i * (n + 1) + j).ravel()
    own = index.ravel()
    keep = centre & (own >= 0)
    rows.append(node_number[keep])
    cols.append(own[keep])
    vals.append(np.full(keep.sum(), -4.0 / h**2))
    for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        a, b = (i + di).ravel(), (j + dj).ravel()
        a = np.where(a < 0, 1, np.where(a > n, n - 1, a))       # mirror ghosts across the walls
        lid_ghost = b > n
        b = np.where(b < 0, 1, np.where(b > n, n - 1, b))
        target = index[a, b]
        keep = centre & (target >= 0)
        rows.append(node_number[keep])
        cols.append(target[keep])
        vals.append(np.full(keep.sum(), 1.0 / h**2))
        shifted = centre & lid_ghost
        w0[node_number[shifted]] += 2.0 * h * lid_profile[i.ravel()[shifted]] / h**2
    matrix = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(nodes, (n - 1) ** 2))
    return matrix, w0


def _interior_stencil(n: int, weights: dict[tuple[int, int], float]) -> sp.csr_matrix:
    """``(n-1)^2 x (n+1)^2`` matrix applying ``sum w_{di,dj} f[i+di, j+dj]`` at the interior nodes."""
    i, j = np.meshgrid(np.arange(1, n), np.arange(1, n), indexing="ij")
    row = np.arange((n - 1) ** 2)
    rows, cols, vals = [], [], []
    for (di, dj), weight in weights.items():
        rows.append(row)
        cols.append(((i + di) * (n + 1) + (j + dj)).ravel())
        vals.append(np.full(row.size, weight))
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=((n - 1) ** 2, (n + 1) ** 2))


@functools.lru_cache(maxsize=4)
def _operators(n: int, lid_key: tuple[float, ...]) -> _Operators:
    h = 1.0 / n
    ghost, w0 = _ghost_map(n, np.asarray(lid_key))
    lap = _interior_stencil(n, {(1, 0): 1 / h**2, (-1, 0): 1 / h**2, (0, 1): 1 / h**2, (0, -1): 1 / h**2,
                                (0, 0): -4 / h**2})
    dx = _interior_stencil(n, {(1, 0): 0.5 / h, (-1, 0): -0.5 / h})
    dy = _interior_stencil(n, {(0, 1): 0.5 / h, (0, -1): -0.5 / h})
    index = _node_index(n).ravel()
    inside = np.flatnonzero(index >= 0)
    embed = sp.csr_matrix((np.ones(inside.size), (inside, index[inside])), shape=((n + 1) ** 2, (n - 1) ** 2))
    lap_w = (lap @ ghost).tocsr()
    return _Operators(n=n, lap_w=lap_w, lap_w_abs=abs(lap_w), dx_w=(dx @ ghost).tocsr(), dy_w=(dy @ ghost).tocsr(),
                      dx_p=(dx @ embed).tocsr(), dy_p=(dy @ embed).tocsr(),
                      w0_lap=lap @ w0, w0_dx=dx @ w0, w0_dy=dy @ w0)


def _parts(ops: _Operators, psi: np.ndarray) -> tuple[np.ndarray, ...]:
    """``(lap^2 psi, psi_x, psi_y, (lap psi)_x, (lap psi)_y)`` at the interior nodes."""
    return (ops.lap_w @ psi + ops.w0_lap, ops.dx_p @ psi, ops.dy_p @ psi,
            ops.dx_w @ psi + ops.w0_dx, ops.dy_w @ psi + ops.w0_dy)


def _residual(ops: _Operators, psi: np.ndarray, nu: float, force: np.ndarray) -> tuple[np.ndarray, float]:
    """``R = nu lap^2 psi - psi_y w_x + psi_x w_y - f`` (``w = lap psi``) and its relative size
    ``max|R| / max(nu |lap^2| |psi| + |psi_y w_x| + |psi_x w_y| + |f|)``: the residual against the
    size of the terms that make it up, so round-off leaves it near ``1e-15`` on every mesh."""
    bilap, psi_x, psi_y, w_x, w_y = _parts(ops, psi)
    residual = nu * bilap + psi_x * w_y - psi_y * w_x - force
    terms = nu * (ops.lap_w_abs @ np.abs(psi) + np.abs(ops.w0_lap)) + np.abs(psi_x * w_y) + np.abs(psi_y * w_x)
    scale = max(float((terms + np.abs(force)).max()), 1e-300)
    return residual, float(np.abs(residual).max() / scale)


def _jacobian(ops: _Operators, psi: np.ndarray, nu: float) -> sp.csc_matrix:
    _, psi_x, psi_y, w_x, w_y = _parts(ops, psi)
    jac = (nu * ops.lap_w - sp.diags(psi_y) @ ops.dx_w - sp.diags(w_x) @ ops.dy_p
           + sp.diags(psi_x) @ ops.dy_w + sp.diags(w_y) @ ops.dx_p)
    return jac.tocsc()


def _lid_profile(n: int, lid: Lid) -> np.ndarray:
    x = np.linspace(0.0, 1.0, n + 1)
    if callable(lid):
        profile = check_finite_array("lid(x)", np.broadcast_to(np.asarray(lid(x), dtype=float), x.shape))
    else:
        profile = np.full(n + 1, check_real("lid", lid))
    return np.asarray(profile, dtype=float)


def solve_steady_cavity(n: int, reynolds: float, *, lid: Lid = 1.0, forcing: Forcing | None = None,
                        initial: np.ndarray | None = None, tolerance: float = 1e-10,
                        max_iterations: int = 30) -> SteadyCavityResult:
    """Newton's method for the steady cavity on ``n x n`` cells (``n`` even, >= 4) at ``Re = reynolds``.

    ``nu = 1/Re`` (unit lid speed and side); ``lid`` is the lid speed or profile ``U(x)``;
    ``forcing(x, y)`` a body force of the stream-function equation; ``initial`` a nodal
    ``(n+1, n+1)`` stream function to start from (default: the Stokes solution, one linear solve).
    Stops when the relative residual is below ``tolerance``; raises :class:`NewtonDivergenceError`
    after ``max_iterations`` steps.
    """
    n = check_integer("n", n, minimum=4)
    if n % 2:
        raise PartflowError(f"n = {n} must be even (the centrelines x = 0.5, y = 0.5 run along mesh lines)")
    nu = 1.0 / check_real("reynolds", reynolds, low=0.0, low_open=True)
    check_real("tolerance", tolerance, low=0.0, low_open=True)
    max_iterations = check_integer("max_iterations", max_iterations, minimum=1)
    profile = _lid_profile(n, lid)
    ops = _operators(n, tuple(profile.tolist()))
    grid = np.linspace(0.0, 1.0, n + 1)
    xi, yi = np.meshgrid(grid[1:-1], grid[1:-1], indexing="ij")
    force = np.zeros((n - 1) ** 2) if forcing is None else check_finite_array(
        "forcing(x, y)", np.broadcast_to(np.asarray(forcing(xi, yi), dtype=float), xi.shape)).ravel()
    start = time.perf_counter()
    if initial is None:
        psi = spla.spsolve((nu * ops.lap_w).tocsc(), force - nu * ops.w0_lap)
    else:
        psi = check_finite_array("initial", initial, shape=(n + 1, n + 1))[1:-1, 1:-1].ravel().copy()
    residual, size = _residual(ops, psi, nu, force)
    steps = 0
    while size > tolerance:
        if steps == max_iterations:
            raise NewtonDivergenceError(f"Newton did not converge at n = {n}, Re = {reynolds:g} in {steps} steps "
                                        f"(relative residual {size:.3g} > tolerance {tolerance:g})", residual=size)
        step = spla.splu(_jacobian(ops, psi, nu), permc_spec="MMD_AT_PLUS_A").solve(-residual)
        steps += 1
        damping = 1.0
        while True:
            trial = psi + damping * step
            trial_residual, trial_size = _residual(ops, trial, nu, force)
            if trial_size < size or damping < 1e-3:
                break
            damping *= 0.5
        if not np.isfinite(trial_size) or trial_size >= size:
            raise NewtonDivergenceError(f"Newton stalled at n = {n}, Re = {reynolds:g} after {steps} steps "
                                        f"(relative residual {size:.3g})", residual=size)
        psi, residual, size = trial, trial_residual, trial_size
    full = np.zeros((n + 1, n + 1))
    full[1:-1, 1:-1] = psi.reshape(n - 1, n - 1)
    return SteadyCavityResult(n=n, reynolds=float(reynolds), psi=full, lid_speed_at_centre=float(profile[n // 2]),
                              residual=size, newton_steps=steps, seconds=time.perf_counter() - start)


def continue_in_reynolds(n: int, targets: Sequence[float], *, tolerance: float = 1e-10,
                         max_halvings: int = 6) -> dict[float, SteadyCavityResult]:
    """Solutions on ``n x n`` cells at each Reynolds number of ``targets`` (increasing): the first from
    the Stokes solution, each next one from the previous; a step in Re whose Newton iteration fails is
    halved (at most ``max_halvings`` times)."""
    values = [check_real("targets", r, low=0.0, low_open=True) for r in targets]
    if not values or any(b <= a for a, b in zip(values[:-1], values[1:], strict=False)):
        raise PartflowError(f"targets = {list(targets)} must be a non-empty increasing sequence")
    check_integer("max_halvings", max_halvings, minimum=0)
    results: dict[float, SteadyCavityResult] = {}
    reached: SteadyCavityResult | None = None
    for target in values:
        trial, halvings = target, 0
        while reached is None or reached.reynolds < target:
            try:
                reached = solve_steady_cavity(n, trial, tolerance=tolerance,
                                              initial=None if reached is None else reached.psi)
                trial = target
            except NewtonDivergenceError:
                if halvings == max_halvings:
                    raise
                halvings += 1
                trial = 0.5 * ((0.0 if reached is None else reached.reynolds) + trial)
        results[target] = reached
    return results


def prolong(result: SteadyCavityResult, n: int) -> np.ndarray:
    """The nodal stream function of ``result`` interpolated bicubically onto ``n x n`` cells (walls 0)."""
    n = check_integer("n", n, minimum=4)
    coarse = np.linspace(0.0, 1.0, result.n + 1)
    fine = np.linspace(0.0, 1.0, n + 1)
    psi = RectBivariateSpline(coarse, coarse, result.psi, kx=3, ky=3)(fine, fine)
    psi[0], psi[-1], psi[:, 0], psi[:, -1] = 0.0, 0.0, 0.0, 0.0
    return psi


@dataclass(frozen=True)
class ManufacturedCase:
    """``psi_e = X(x) Y(y)``, ``X = 16 x^2 (1 - x)^2``, ``Y = y^2 (y - 1)``: no slip on three walls and the
    lid profile ``U(x) = X(x)``; ``forcing`` is the stream-function operator applied to ``psi_e``."""

    reynolds: float

    @staticmethod
    def _factors() -> tuple[np.polynomial.Polynomial, np.polynomial.Polynomial]:
        poly = np.polynomial.Polynomial
        return 16.0 * poly([0, 0, 1]) * poly([1, -1]) ** 2, poly([0, 0, -1, 1])

    def stream_function(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        big_x, big_y = self._factors()
        return big_x(x) * big_y(y)

    def lid(self, x: np.ndarray) -> np.ndarray:
        return self._factors()[0](x)

    def forcing(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``f = nu lap^2 psi_e - psi_y (lap psi_e)_x + psi_x (lap psi_e)_y``."""
        big_x, big_y = self._factors()
        dx = [big_x.deriv(k)(x) if k else big_x(x) for k in range(5)]
        dy = [big_y.deriv(k)(y) if k else big_y(y) for k in range(5)]
        bilap = dx[4] * dy[0] + 2.0 * dx[2] * dy[2] + dx[0] * dy[4]
        lap_x = dx[3] * dy[0] + dx[1] * dy[2]
        lap_y = dx[2] * dy[1] + dx[0] * dy[3]
        return bilap / self.reynolds - dx[0] * dy[1] * lap_x + dx[1] * dy[0] * lap_y


def manufactured_error(n: int, reynolds: float) -> float:
    """``max |psi - psi_e|`` at the nodes for :class:`ManufacturedCase` on ``n x n`` cells (order 2 expected)."""
    case = ManufacturedCase(check_real("reynolds", reynolds, low=0.0, low_open=True))
    result = solve_steady_cavity(n, reynolds, lid=case.lid, forcing=case.forcing)
    grid = np.linspace(0.0, 1.0, result.n + 1)
    exact = case.stream_function(*np.meshgrid(grid, grid, indexing="ij"))
    return float(np.abs(result.psi - exact).max())
