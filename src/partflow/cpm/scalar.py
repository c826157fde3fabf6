"""Characteristic particle method (CPM) for scalar conservation laws ``u_t + f(u)_x = 0``.

Seed slides "Linear Problem" and "Burger's Equation (1)-(2)": particles carry ``u`` and move
with the characteristic speed ``dx/dt = f'(u)``, so ``u`` is constant along each path
(``u(x, t) = u(x - a dt, t - dt)`` for linear advection). A particle is added at the midpoint of
a gap wider than ``add_spacing`` with the linearly interpolated value; for Burgers' equation
``f'(u) = u`` is linear, so this value lies on the centred fan through the two neighbours
(a rarefaction fan is reproduced exactly). Particles closer than ``merge_spacing`` whose
values differ by at most ``merge_jump`` are merged conservatively, the pairs chosen so that
mirrored data get mirrored merges. Where two regular neighbours meet, a shock particle is
created (catching at once any further neighbour met at the same point); it moves with the
Rankine-Hugoniot speed ``sigma = (f(u_L) - f(u_R))/(u_L - u_R)`` and absorbs the particles
that run into it. The solution is the piecewise-linear interpolant of the particles,
discontinuous at shocks.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from partflow.cpm.impl import scalar_kernels as kernels
from partflow.cpm.impl.interpolation import integrate_nodes, interpolate_nodes
from partflow.cpm.stats import CPMStats
from partflow.errors import InvalidArgumentError, SimulationBlowUpError
from partflow.progress import report
from partflow.systems.scalar import ScalarLaw
from partflow.validation import check_choice, check_finite_array, check_inside, check_integer, check_real


@dataclass
class ScalarCPMStats(CPMStats):
    """Event counters accumulated over a run (the kernel's ``counters``, in ``kernels.COUNTER_NAMES`` order)."""

    nonconservative_merges: int = 0
    shock_merges: int = 0


@dataclass
class Trajectory:
    """Particle positions recorded at output times, for x-t plots (Hwang's slide "Particle Trajectory")."""

    times: list[float] = field(default_factory=list)
    positions: list[np.ndarray] = field(default_factory=list)
    is_shock: list[np.ndarray] = field(default_factory=list)


class ScalarCPM:
    """Scalar characteristic particle method on ``[x_left, x_right]``.

    ``boundary="periodic"`` wraps particles across the ends (a shock that would form across the
    periodic seam, or two shocks that meet on the seam itself, is not supported and raises; two
    shocks that meet beside it merge); ``"open"`` removes outgoing particles and, where
    ``inflow_left``/``inflow_right`` is given and its characteristic enters, adds particles with
    that constant state at the end. Outside the particle hull the end values continue.
    """

    def __init__(self, law: ScalarLaw, positions: np.ndarray, values: np.ndarray, *, x_left: float,
                 x_right: float, add_spacing: float, merge_spacing: float | None = None,
                 merge_jump: float | None = None, dt_max: float | None = None,
                 boundary: str = "open", inflow_left: float | None = None,
                 inflow_right: float | None = None,
                 shocks: Sequence[tuple[float, float, float]] = ()) -> None:
        if not isinstance(law, ScalarLaw):
            raise InvalidArgumentError(f"law must be a ScalarLaw, got {law!r}")
        self.law = law
        self.x_left = check_real("x_left", x_left)
        self.x_right = check_real("x_right", x_right)
        if self.x_left >= self.x_right:
            raise InvalidArgumentError(f"x_left = {x_left} must be below x_right = {x_right}")
        x = check_finite_array("positions", positions, ndim=1)
        u = check_finite_array("values", values, ndim=1, shape=(x.size,))
        self.boundary = check_choice("boundary", boundary, ("open", "periodic"))
        if x.size < 2:
            raise InvalidArgumentError(f"positions has {x.size} particle(s); at least 2 are needed")
        if np.any(np.diff(x) < 0):
            raise InvalidArgumentError("positions must be sorted in increasing order")
        domain = "the domain [x_left, x_right]"
        check_inside("positions", x, self.x_left, self.x_right, domain)
        if len(shocks):
            triples = check_finite_array("shocks", [tuple(s) for s in shocks], ndim=2, shape=(None, 3))
            check_inside("shock position shocks[:, 0]", triples[:, 0], self.x_left, self.x_right, domain)
        self.add_spacing = check_real("add_spacing", add_spacing, low=0.0, low_open=True)
        self.merge_spacing = check_real("merge_spacing", 0.1 * self.add_spacing if merge_spacing is None
                                        else merge_spacing, low=0.0, high=0.5 * self.add_spacing)
        spread = float(np.ptp(u)) if u.size else 0.0
        self.merge_jump = check_real("merge_jump", 1e-2 * spread if merge_jump is None else merge_jump,
                                     low=0.0)
        speed_scale = max(float(np.max(np.abs(law.characteristic_speed(u)))), 1e-12)
        self.dt_max = check_real("dt_max", 0.5 * self.add_spacing / speed_scale if dt_max is None
                                 else dt_max, low=0.0, low_open=True)
        self.inflow_left = np.nan if inflow_left is None else check_real("inflow_left", inflow_left)
        self.inflow_right = np.nan if inflow_right is None else check_real("inflow_right", inflow_right)
        self.time = 0.0
        self.stats = ScalarCPMStats()
        self._counters = np.zeros(kernels.COUNTER_COUNT, dtype=np.int64)
        self._allocate(x, u, shocks)

    def _allocate(self, x: np.ndarray, u: np.ndarray, shocks: Sequence[tuple[float, float, float]]) -> None:
        kinds = np.zeros(x.size, dtype=np.int64)
        gxl = x.copy()
        gul = u.copy()
        gxr = x.copy()
        gur = u.copy()
        xs, us = list(x), list(u)
        extra: list[tuple[float, float, float]] = []
        for k, shock in enumerate(shocks):
            position, left, right = (check_real(f"shocks[{k}][{j}]", v) for j, v in enumerate(shock))
            if not (self.law.characteristic_speed(np.array([left]))[0]
                    > self.law.characteristic_speed(np.array([right]))[0]):
                raise InvalidArgumentError(
                    f"shocks[{k}] = {shock} violates the Lax condition f'(u_L) > f'(u_R)")
            extra.append((position, left, right))
        if extra:
            pos = np.array(xs + [e[0] for e in extra])
            order = np.argsort(pos, kind="stable")
            kinds = np.concatenate([kinds, np.ones(len(extra), dtype=np.int64)])[order]
            us = np.array(us + [0.5 * (e[1] + e[2]) for e in extra])[order]
            gul = np.concatenate([gul, [e[1] for e in extra]])[order]
            gur = np.concatenate([gur, [e[2] for e in extra]])[order]
            gxl = pos[order].copy()
            gxr = pos[order].copy()
            xs = pos[order]
        self.n = len(xs)
        capacity = max(64, 4 * self.n)
        self._x = np.zeros(capacity)
        self._u = np.zeros(capacity)
        self._kind = np.zeros(capacity, dtype=np.int64)
        self._g = np.zeros((4, capacity))
        self._x[:self.n] = xs
        self._u[:self.n] = us
        self._kind[:self.n] = kinds
        self._g[0, :self.n], self._g[1, :self.n] = gxl, gul
        self._g[2, :self.n], self._g[3, :self.n] = gxr, gur

    def _grow(self) -> None:
        capacity = 2 * self._x.size
        for name in ("_x", "_u", "_kind"):
            old = getattr(self, name)
            new = np.zeros(capacity, dtype=old.dtype)
            new[:self.n] = old[:self.n]
            setattr(self, name, new)
        g = np.zeros((4, capacity))
        g[:, :self.n] = self._g[:, :self.n]
        self._g = g

    def advance(self, t_end: float, *, max_steps: int = 10_000_000) -> None:
        """Advance to time ``t_end`` (at least the current time)."""
        check_real("t_end", t_end, low=self.time)
        max_steps = check_integer("max_steps", max_steps, minimum=1)
        while True:
            gxl, gul, gxr, gur = self._g
            n, t, status = kernels.advance(
                self._x, self._u, self._kind, gxl, gul, gxr, gur, self.n, self.time, t_end, self.dt_max,
                self.law.code, self.law.speed, self.add_spacing, self.merge_spacing, self.merge_jump,
                self.boundary == "periodic", self.x_left, self.x_right, self.inflow_left,
                self.inflow_right, self._counters, max_steps)
            self.n, self.time = int(n), float(t)
            report(self.time)
            if status == kernels.STATUS_FULL:
                self._grow()
                continue
            break
        self._sync_stats()
        if status == kernels.STATUS_NONFINITE:
            raise SimulationBlowUpError(f"non-finite particle state at t = {self.time:g}",
                                        step=self.stats.steps, time=self.time)
        if status == kernels.STATUS_SEAM_COLLISION:
            raise SimulationBlowUpError(
                f"a shock would form, or two shocks merge, on the periodic seam x = {self.x_left:g} at "
                f"t = {self.time:g};"
                " shift the domain so that the seam lies in an expansion", step=self.stats.steps,
                time=self.time)
        if status == kernels.STATUS_STEP_LIMIT:
            raise SimulationBlowUpError(f"max_steps = {max_steps} reached at t = {self.time:g}",
                                        step=self.stats.steps, time=self.time)

    def _sync_stats(self) -> None:
        c = self._counters
        self.stats = ScalarCPMStats(**{name: int(v) for name, v in zip(kernels.COUNTER_NAMES, c, strict=True)})

    @property
    def positions(self) -> np.ndarray:
        """Positions of all particles (regular and shock), sorted."""
        return self._x[:self.n].copy()

    @property
    def values(self) -> np.ndarray:
        """Values of the regular particles (entries of shock particles are ``nan``)."""
        out = self._u[:self.n].copy()
        out[self.is_shock] = np.nan
        return out

    @property
    def is_shock(self) -> np.ndarray:
        return self._kind[:self.n] == kernels.SHOCK

    def node_values(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, u_left, u_right)`` of every node; a shock has ``u_left != u_right``."""
        gxl, gul, gxr, gur = self._g
        left, right = kernels.node_values(self._x, self._u, self._kind, gxl, gul, gxr, gur, self.n)
        return self.positions, left, right

    def shocks(self) -> list[tuple[float, float, float]]:
        """``(x_s, u_L, u_R)`` of every shock particle."""
        x, left, right = self.node_values()
        return [(float(x[i]), float(left[i]), float(right[i])) for i in np.flatnonzero(self.is_shock)]

    def _periodic_nodes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x, left, right = self.node_values()
        if self.boundary != "periodic":
            return x, left, right
        length = self.x_right - self.x_left
        return (np.concatenate([[x[-1] - length], x, [x[0] + length]]),
                np.concatenate([[left[-1]], left, [left[0]]]),
                np.concatenate([[right[-1]], right, [right[0]]]))

    def evaluate(self, query: np.ndarray) -> np.ndarray:
        """The piecewise-linear interpolant ``u(x)`` at ``query`` (right value exactly at a shock)."""
        q = check_finite_array("query", query, ndim=1)
        if self.boundary == "periodic":
            q = self.x_left + np.mod(q - self.x_left, self.x_right - self.x_left)
        x, left, right = self._periodic_nodes()
        return interpolate_nodes(x, left, right, x.size, q)

    def integral(self) -> float:
        """``int u dx`` of the interpolant over ``[x_left, x_right]`` (mass)."""
        x, left, right = self._periodic_nodes()
        return float(integrate_nodes(x, left, right, x.size, self.x_left, self.x_right))

    def run(self, times: Sequence[float], trajectory: Trajectory | None = None) -> None:
        """Advance through the increasing output ``times``, recording into ``trajectory``."""
        for t in times:
            self.advance(t)
            if trajectory is not None:
                trajectory.times.append(self.time)
                trajectory.positions.append(self.positions)
                trajectory.is_shock.append(self.is_shock)


def sample_particles(law: ScalarLaw, u0: Callable[[np.ndarray], np.ndarray], x_left: float,
                     x_right: float, count: int, *, periodic: bool = False, jumps: Sequence[float] = ()
                     ) -> tuple[np.ndarray, np.ndarray, list[tuple[float, float, float]]]:
    """Initial particles: ``count`` uniformly spaced particles carrying ``u0(x)``.

    At each jump location ``x_j`` the one-sided limits ``u_L = u0(x_j - 0)``, ``u_R = u0(x_j + 0)``
    (taken 1e-12 to either side) give a shock particle ``(x_j, u_L, u_R)`` when
    ``f'(u_L) > f'(u_R)`` (Lax), and otherwise a coincident pair of regular particles that opens
    into the rarefaction fan. With ``periodic=True`` the image point ``x_right`` is left out.
    Returns ``(positions, values, shocks)`` for :class:`ScalarCPM`.
    """
    xl = check_real("x_left", x_left)
    xr = check_real("x_right", x_right)
    if xl >= xr:
        raise InvalidArgumentError(f"x_left = {x_left} must be below x_right = {x_right}")
    count = check_integer("count", count, minimum=2)
    x = np.linspace(xl, xr, count, endpoint=not periodic)
    pairs: list[np.ndarray] = []
    shocks: list[tuple[float, float, float]] = []
    for j, xj in enumerate(jumps):
        xj = check_real(f"jumps[{j}]", xj, low=xl, high=xr)
        x = x[np.abs(x - xj) > 1e-12]
        left, right = (float(np.asarray(u0(np.array([xj + d])), dtype=float)[0]) for d in (-1e-12, 1e-12))
        speeds = law.characteristic_speed(np.array([left, right]))
        if speeds[0] > speeds[1]:
            shocks.append((xj, left, right))
        else:
            pairs.append(np.array([xj - 1e-12, xj + 1e-12]))
    points = np.sort(np.concatenate([x, *pairs]))
    values = check_finite_array("u0(x)", np.asarray(u0(points), dtype=float), ndim=1)
    for pair in pairs:
        points[np.searchsorted(points, pair)] = 0.5 * (pair[0] + pair[1])
    return points, values, shocks
