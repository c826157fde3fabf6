"""Characteristic particle method for systems (Hwang's slides "Particle Method" to "Particle Trajectory").

Family ``k`` has particles that move with ``dx/dt = lambda_k`` and carry the invariant ``w_k``
(updated along the path with the source, Hwang's slide "Regular Particles (Transmitted)"); every other
invariant is interpolated linearly between the bracketing particles of its own family (seed
"Regular Particles (Interpolated)"). Positions advance by Heun's rule (the speeds at the start
and at the predicted end of the step). Gaps wider than ``add_spacing`` get a particle at the
midpoint; of two particles closer than ``merge_spacing`` whose values differ by at most
``merge_jump`` the one whose removal changes the interpolant least is removed (Hwang's slide "Particle
Management"). Where two particles of family ``k`` cross, a ``k``-shock particle is created; its
incoming invariants are those of the nearest particles on each side, the outgoing ones and its
speed solve the Rankine-Hugoniot relation (Hwang's slide "Shock Particle (1)", the system's exact shock curves); it
absorbs the family-``k`` particles that reach it and resets the invariant of any other particle
that crosses it to the value on its new side, placing it on its broken characteristic (old speed
up to the meeting, the speed of the new side after it). At a boundary the outgoing invariant is
interpolated at the wall (Hwang's slide "Boundary Condition") and the incoming one follows from the
condition; a particle is emitted at the wall when the gap to the wall exceeds ``add_spacing``,
and a coincident pair (old and new value) when an outgoing jump (a coincident pair) has left
through the wall during the step, placed where its characteristic has travelled since. When the
step ends on a breakpoint of the boundary law (a sudden valve closure) the boundary Riemann
problem of the system gives the wave that starts at the wall (a shock particle or a pair).

Two shock particles that meet, or a shock that reaches a wall with a condition, end a time step
and are resolved the front-tracking way by the Riemann problem of the states that remain
(:mod:`partflow.cpm.system_events`).

The interior algorithm (chains, Heun steps, shock particles, collisions) works for any number of
families; the wall treatment assumes the two water-hammer families of :class:`WaterHammerSystem`.
Modules: shock particles in :mod:`~partflow.cpm.system_shocks`, interactions in
:mod:`~partflow.cpm.system_events`, walls in :mod:`~partflow.cpm.system_walls`, additions, merges
and integrals in :mod:`~partflow.cpm.system_management`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from partflow.cpm.boundaries import Boundary, FreeBoundary, HeadBoundary, VelocityBoundary
from partflow.cpm.impl.interpolation import interpolate_nodes
from partflow.cpm.stats import CPMStats
from partflow.cpm.system_events import EventMixin
from partflow.cpm.system_management import ManagementMixin
from partflow.cpm.system_shocks import ShockParticle, ShockParticleMixin
from partflow.cpm.system_walls import WallMixin
from partflow.cpm.waves import riemann_waves
from partflow.errors import InvalidArgumentError, SimulationBlowUpError
from partflow.progress import report
from partflow.systems.characteristic import CharacteristicSystem, WaterHammerSystem
from partflow.validation import check_finite_array, check_inside, check_integer, check_real


@dataclass
class SystemTrajectory:
    """Positions per family and of the shock particles at output times (x-t plots)."""

    times: list[float] = field(default_factory=list)
    positions: list[list[np.ndarray]] = field(default_factory=list)
    shocks: list[list[tuple[int, float]]] = field(default_factory=list)


@dataclass
class SystemCPMStats(CPMStats):
    """Event counters accumulated over a run: also wall emissions, particles that crossed a shock of
    another family, shock-shock collisions and shock reflections at walls."""

    emissions: int = 0
    crossings: int = 0
    #: most sweeps the shock-state fixed point of one step needed
    max_sweeps: int = 0
    #: over every shock particle after every step (and at the start): the largest relative
    #: Rankine-Hugoniot residual, the smallest relative Lax margin, the largest ``|h|, |v|`` on
    #: either side, and how many shock states were checked
    #: (:meth:`~partflow.cpm.system_shocks.ShockParticleMixin.shock_residuals`)
    max_rh_residual: float = 0.0
    min_lax_margin: float = float("inf")
    max_shock_state: float = 0.0
    shock_checks: int = 0
    collisions: int = 0
    reflections: int = 0


class SystemCPM(ShockParticleMixin, EventMixin, WallMixin, ManagementMixin):
    """CPM for a :class:`CharacteristicSystem` on ``[x_left, x_right]``.

    Build one with :meth:`from_profile`. ``left``/``right`` are boundary conditions from
    :mod:`partflow.cpm.boundaries` (a free end continues the end state).
    """

    def __init__(self, system: CharacteristicSystem, positions: list[np.ndarray], values: list[np.ndarray],
                 shocks: list[ShockParticle], *, x_left: float, x_right: float, add_spacing: float,
                 merge_spacing: float | None = None, merge_jump: float = 0.0, cfl: float = 0.5,
                 left: Boundary | None = None, right: Boundary | None = None) -> None:
        if not isinstance(system, CharacteristicSystem):
            raise InvalidArgumentError(f"system must be a CharacteristicSystem, got {system!r}")
        self.system = system
        self.x_left = check_real("x_left", x_left)
        self.x_right = check_real("x_right", x_right)
        if self.x_left >= self.x_right:
            raise InvalidArgumentError(f"x_left = {x_left} must be below x_right = {x_right}")
        self.add_spacing = check_real("add_spacing", add_spacing, low=0.0, low_open=True)
        self.merge_spacing = check_real("merge_spacing", 0.1 * self.add_spacing if merge_spacing is None
                                        else merge_spacing, low=0.0, high=0.5 * self.add_spacing)
        self.merge_jump = check_real("merge_jump", merge_jump, low=0.0)
        self.cfl = check_real("cfl", cfl, low=0.0, high=1.0, low_open=True)
        self.left = left if left is not None else FreeBoundary()
        self.right = right if right is not None else FreeBoundary()
        for name, bc in (("left", self.left), ("right", self.right)):
            if not isinstance(bc, FreeBoundary | HeadBoundary | VelocityBoundary):
                raise InvalidArgumentError(f"{name} must be a boundary condition, got {bc!r}")
            if not isinstance(bc, FreeBoundary) and not isinstance(system, WaterHammerSystem):
                raise InvalidArgumentError(f"{name} = {bc!r} needs a WaterHammerSystem (w+- = (h +- v)/2)")
        m = system.families
        if len(positions) != m or len(values) != m:
            raise InvalidArgumentError(f"positions and values need one array per family ({m})")
        self.x = [check_finite_array(f"positions[{k}]", p, ndim=1).copy() for k, p in enumerate(positions)]
        self.w = [check_finite_array(f"values[{k}]", v, ndim=1, shape=(self.x[k].size,)).copy()
                  for k, v in enumerate(values)]
        for k in range(m):
            if self.x[k].size < 2:
                raise InvalidArgumentError(f"family {k} has {self.x[k].size} particle(s); at least 2 are needed")
            if np.any(np.diff(self.x[k]) < 0):
                raise InvalidArgumentError(f"positions[{k}] must be sorted in increasing order")
            check_inside(f"positions[{k}]", self.x[k], self.x_left, self.x_right, "the domain [x_left, x_right]")
        check_inside("shock positions", np.array([s.x for s in shocks], dtype=float), self.x_left, self.x_right,
                     "the domain [x_left, x_right]")
        self.shocks = sorted(shocks, key=lambda s: (s.x, s.family))
        self.time = 0.0
        self.stats = SystemCPMStats()
        self.wall = {True: 0.0, False: 0.0}
        self._fresh_walls: set[bool] = set()  # walls whose node was set by a reflection this step
        #: ``(kind, t, x)`` of every shock collision and shock reflection at a wall
        self.events: list[tuple[str, float, float]] = []
        for at_left in (True, False):
            if not isinstance(self._boundary(at_left), FreeBoundary):
                self.wall[at_left] = self._boundary(at_left).incoming(self._outgoing_at_wall(at_left), 0.0, at_left)
        self._record_shock_residuals()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_profile(cls, system: CharacteristicSystem, h0: Callable[[np.ndarray], np.ndarray],
                     v0: Callable[[np.ndarray], np.ndarray], *, x_left: float, x_right: float, count: int,
                     jumps: tuple[float, ...] = (), **options: object) -> SystemCPM:
        """Particles of every family at ``count`` uniform positions with the invariants of
        ``h0(x), v0(x)``; each jump location is split with the system's Riemann solver into one wave per
        family (:func:`~partflow.cpm.waves.riemann_waves`): a shock particle if the Lax condition
        holds, otherwise a coincident pair of that family (a rarefaction fan or a linearly
        degenerate jump)."""
        xl = check_real("x_left", x_left)
        xr = check_real("x_right", x_right)
        if xl >= xr:
            raise InvalidArgumentError(f"x_left = {x_left} must be below x_right = {x_right}")
        count = check_integer("count", count, minimum=2)
        m = system.families
        grid = np.linspace(xl, xr, count)
        for xj in jumps:
            grid = grid[np.abs(grid - check_real("jump", xj, low=xl, high=xr)) > 1e-12]
        h_grid, v_grid = np.asarray(h0(grid), dtype=float), np.asarray(v0(grid), dtype=float)
        check_finite_array("initial h", h_grid)
        check_finite_array("initial v", v_grid)
        system.check_states("the initial data", h_grid, v_grid)
        w_grid = system.invariants(h_grid, v_grid)
        positions = [list(grid) for _ in range(m)]
        values = [list(w_grid[k]) for k in range(m)]
        shocks: list[ShockParticle] = []
        for xj in jumps:
            probe = np.array([xj - 1e-12, xj + 1e-12])
            h_sides, v_sides = np.asarray(h0(probe), dtype=float), np.asarray(v0(probe), dtype=float)
            system.check_states(f"the initial data at the jump x = {xj:g}", h_sides, v_sides)
            w_sides = system.invariants(h_sides, v_sides)
            for wave in riemann_waves(system, w_sides[:, 0], w_sides[:, 1]):
                k = wave.family
                if wave.is_shock:
                    shocks.append(ShockParticle(k, xj, wave.w_left, wave.w_right, wave.sigma))
                else:
                    positions[k] += [xj, xj]
                    values[k] += [wave.w_left[k], wave.w_right[k]]
        xs, ws = [], []
        for k in range(m):
            p = np.array(positions[k])
            order = np.argsort(p, kind="stable")
            xs.append(p[order])
            ws.append(np.array(values[k])[order])
        return cls(system, xs, ws, shocks, x_left=xl, x_right=xr, **options)

    # ------------------------------------------------------------------ interpolation
    def _incoming_family(self, at_left: bool) -> int:
        return self.system.families - 1 if at_left else 0

    def _boundary(self, at_left: bool) -> Boundary:
        return self.left if at_left else self.right

    def _chain(self, k: int, x: list[np.ndarray], w: list[np.ndarray], shock_x: np.ndarray,
               walls: bool = True, with_order: bool = False) -> tuple[np.ndarray, ...]:
        """Nodes of family ``k``: its particles, every shock (jump in ``w_k``) and a wall node, sorted;
        ``with_order`` adds the sorting permutation (entries below ``x[k].size`` are particles)."""
        nx = [x[k]]
        nl = [w[k]]
        nr = [w[k]]
        key = [np.zeros(x[k].size)]
        if self.shocks:
            nx.append(shock_x)
            nl.append(np.array([s.w_left[k] for s in self.shocks]))
            nr.append(np.array([s.w_right[k] for s in self.shocks]))
            key.append(np.sign([s.family - k for s in self.shocks]).astype(float))
        for at_left in (True, False):
            if walls and not isinstance(self._boundary(at_left), FreeBoundary) \
                    and k == self._incoming_family(at_left):
                edge = self.x_left if at_left else self.x_right
                nx.append(np.array([edge]))
                nl.append(np.array([self.wall[at_left]]))
                nr.append(np.array([self.wall[at_left]]))
                key.append(np.array([-2.0 if at_left else 2.0]))
        px, pl, pr, pk = (np.concatenate(a) for a in (nx, nl, nr, key))
        order = np.lexsort((pk, px))
        return (px[order], pl[order], pr[order]) + ((order,) if with_order else ())

    def _invariants_at(self, k: int, xk: np.ndarray, wk: np.ndarray,
                       chains: list[tuple[np.ndarray, ...]]) -> np.ndarray:
        """All invariants at particles ``xk`` of family ``k`` carrying ``wk``: the own one carried,
        the others interpolated (right limit for slower families, left limit for faster ones,
        since at a common point the slower waves lie to the left)."""
        out = np.empty((self.system.families, xk.size))
        for j in range(self.system.families):
            if j == k:
                out[j] = wk
            else:
                cx, cl, cr = chains[j]
                out[j] = interpolate_nodes(cx, cl, cr, cx.size, xk, 1 if j < k else -1)
        return out

    def _chains(self, x: list[np.ndarray], w: list[np.ndarray],
                shock_x: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        return [self._chain(k, x, w, shock_x) for k in range(self.system.families)]

    def evaluate(self, query: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(h, v)`` of the piecewise-linear invariants at ``query`` (right limits at jumps)."""
        q = check_finite_array("query", query, ndim=1)
        chains = self._chains(self.x, self.w, self._shock_x())
        w = np.array([interpolate_nodes(cx, cl, cr, cx.size, q, 1) for cx, cl, cr in chains])
        return self.system.primitive(w)

    def breakpoints(self) -> np.ndarray:
        """Every node of every family's chain (particles, shock particles, wall nodes), sorted: between
        two consecutive ones the interpolant is linear in the invariants (:mod:`partflow.cpm.norms`)."""
        chains = self._chains(self.x, self.w, self._shock_x())
        return np.unique(np.concatenate([c[0] for c in chains]))

    def _shock_x(self) -> np.ndarray:
        return np.array([s.x for s in self.shocks], dtype=float)

    def _step(self, dt: float) -> None:
        m = self.system.families
        sx0 = self._shock_x()
        chains = self._chains(self.x, self.w, sx0)
        w0 = [self._invariants_at(k, self.x[k], self.w[k], chains) for k in range(m)]
        lam0 = [self.system.speeds(w0[k])[k] for k in range(m)]
        sig0 = np.array([s.sigma for s in self.shocks], dtype=float)
        x_pred = [self.x[k] + dt * lam0[k] for k in range(m)]
        for shock, position in zip(self.shocks, sx0 + dt * sig0, strict=True):
            shock.x = float(position)
        friction = getattr(self.system, "friction", 0.0) > 0.0
        w_pred = [self.system.relax(k, self.w[k], w0[k], dt) for k in range(m)] if friction else self.w
        x_int, w_int = self._interact(self.x, sx0, x_pred, w_pred, count=False)
        sig1 = np.array([s.sigma for s in self.shocks], dtype=float)
        chains = self._chains(x_int, w_int, self._shock_x())
        w1 = [self._invariants_at(k, x_pred[k], w_pred[k], chains) for k in range(m)]
        lam1 = [self.system.speeds(w1[k])[k] for k in range(m)]
        x_new = [self.x[k] + 0.5 * dt * (lam0[k] + lam1[k]) for k in range(m)]
        w_new = self.w
        if friction:  # seed update with the other invariant averaged over the step (Heun)
            w_new = [self.system.relax(k, self.w[k], 0.5 * (w0[k] + w1[k]), dt) for k in range(m)]
        for shock, position in zip(self.shocks, sx0 + 0.5 * dt * (sig0 + sig1), strict=True):
            shock.x = float(position)
        self.time += dt
        self.stats.steps += 1
        self.stats.particle_updates += sum(x.size for x in self.x) + len(self.shocks)
        self.x, self.w = self._interact(self.x, sx0, x_new, w_new, count=True, paths=(lam0, dt))
        for k in range(m):  # keep coincident pairs (travelling jumps) exactly coincident
            x = self.x[k]
            near = np.flatnonzero(np.abs(np.diff(x)) <= 1e-12 * (1.0 + np.abs(x[1:])))
            x[near + 1] = x[near]
        self._resolve_collisions()
        self._dissolve_weak_shocks()
        self._form_shocks()
        self._reflect_shocks()
        self._walls()
        self._manage()
        self._record_shock_residuals()
        for k in range(m):
            if not (np.all(np.isfinite(self.x[k])) and np.all(np.isfinite(self.w[k]))):
                raise SimulationBlowUpError(f"non-finite particle state in family {k} at t = {self.time:g}",
                                            step=self.stats.steps, time=self.time)

    def _time_step(self, t_end: float) -> float:
        """``CFL add_spacing / max|lambda|``, cut at the first meeting of two neighbours of one family
        (not below a twentieth of that), at the next shock-shock or shock-wall meeting, at ``t_end``
        and at the boundary laws' breakpoints."""
        chains = self._chains(self.x, self.w, self._shock_x())
        speeds = [self.system.speeds(self._invariants_at(k, self.x[k], self.w[k], chains))[k]
                  for k in range(self.system.families)]
        dt = self.cfl * self.add_spacing / max(max(np.max(np.abs(lam), initial=0.0) for lam in speeds), 1e-12)
        with np.errstate(divide="ignore", invalid="ignore"):
            meeting = [np.diff(x) / (lam[:-1] - lam[1:]) for x, lam in zip(self.x, speeds, strict=True)
                       if x.size > 1 and np.any(lam[:-1] > lam[1:])]
            first = min((float(np.min(m[m > 0], initial=np.inf)) for m in meeting), default=np.inf)
        dt = min(dt, max(first, 0.05 * dt), self._event_time())
        dt = min(dt, t_end - self.time)
        for bc in (self.left, self.right):
            for b in bc.breakpoints:
                if self.time < b - 1e-12 * max(1.0, abs(b)) and self.time + dt > b:
                    dt = b - self.time
        return dt

    def advance(self, t_end: float, *, max_steps: int = 1_000_000) -> None:
        """Advance to ``t_end``."""
        t_end = check_real("t_end", t_end, low=self.time)
        max_steps = check_integer("max_steps", max_steps, minimum=1)
        for _ in range(max_steps):
            if self.time >= t_end - 1e-13 * max(1.0, abs(t_end)):
                self.time = max(self.time, t_end)
                return
            self._step(self._time_step(t_end))
            report(self.time)
        raise SimulationBlowUpError(f"max_steps = {max_steps} reached at t = {self.time:g}",
                                    step=self.stats.steps, time=self.time)

    def run(self, times: Sequence[float] | np.ndarray, trajectory: SystemTrajectory | None = None,
            probe: float | None = None) -> list[tuple[float, float]]:
        """Advance through ``times``; record positions into ``trajectory``; return ``(h, v)`` at
        ``probe`` (a position) after each time, if given."""
        samples: list[tuple[float, float]] = []
        for t in times:
            self.advance(float(t))
            if trajectory is not None:
                trajectory.times.append(self.time)
                trajectory.positions.append([x.copy() for x in self.x])
                trajectory.shocks.append([(s.family, s.x) for s in self.shocks])
            if probe is not None:
                h, v = self.evaluate(np.array([float(probe)]))
                samples.append((float(h[0]), float(v[0])))
        return samples
