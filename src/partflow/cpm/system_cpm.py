"""Characteristic particle method for systems (seed slides "Particle Method" to "Particle Trajectory").

Family ``k`` has particles that move with ``dx/dt = lambda_k`` and carry the invariant ``w_k``
(updated along the path with the source, seed "Regular Particles (Transmitted)"); every other
invariant is interpolated linearly between the bracketing particles of its own family (seed
"Regular Particles (Interpolated)"). Positions advance by Heun's rule (the speeds at the start
and at the predicted end of the step). Gaps wider than ``add_spacing`` get a particle at the
midpoint; particles closer than ``merge_spacing`` whose values differ by at most
``merge_jump`` are merged into one at the midpoint with the mean value (seed "Particle
Management"). Where two particles of family ``k`` cross, a ``k``-shock particle is created; its
incoming invariants are those of the nearest particles on each side, the outgoing ones and its
speed solve the Rankine-Hugoniot relation (seed "Shock Particle (1)", :func:`solve_shock`); it
absorbs the family-``k`` particles that reach it and resets the invariant of any other particle
that crosses it to the value on its new side. At a boundary the outgoing invariant is
interpolated at the wall (seed "Boundary Condition") and the incoming one follows from the
condition; a particle is emitted at the wall when the gap to the wall exceeds ``add_spacing``,
and a coincident pair (old and new value) when the incoming value jumps by more than
``merge_jump`` within a step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from partflow.cpm.boundaries import Boundary, FreeBoundary, HeadBoundary, VelocityBoundary
from partflow.cpm.impl.interpolation import interpolate_nodes
from partflow.cpm.systems import CharacteristicSystem, satisfies_lax, solve_shock
from partflow.errors import InvalidArgumentError, PartflowError, SimulationBlowUpError
from partflow.validation import check_finite_array, check_integer, check_real


@dataclass
class ShockParticle:
    """A ``family``-shock at ``x`` between invariant vectors ``w_left`` and ``w_right``."""

    family: int
    x: float
    w_left: np.ndarray
    w_right: np.ndarray
    sigma: float


@dataclass
class SystemTrajectory:
    """Positions per family and of the shock particles at output times (x-t plots)."""

    times: list[float] = field(default_factory=list)
    positions: list[list[np.ndarray]] = field(default_factory=list)
    shocks: list[list[tuple[int, float]]] = field(default_factory=list)


@dataclass
class SystemCPMStats:
    steps: int = 0
    particle_updates: int = 0
    additions: int = 0
    merges: int = 0
    emissions: int = 0
    shocks_created: int = 0
    absorbed: int = 0
    crossings: int = 0


class SystemCPM:
    """CPM for a :class:`CharacteristicSystem` on ``[x_left, x_right]``.

    Build one with :meth:`from_profile`. ``left``/``right`` are boundary conditions from
    :mod:`partflow.cpm.boundaries` (a free end continues the end state).
    """

    def __init__(self, system: CharacteristicSystem, positions: list[np.ndarray], values: list[np.ndarray],
                 shocks: list[ShockParticle], *, x_left: float, x_right: float, add_spacing: float,
                 merge_spacing: float | None = None, merge_jump: float = 0.0, cfl: float = 0.5,
                 left: Boundary | None = None, right: Boundary | None = None) -> None:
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
        self.shocks = sorted(shocks, key=lambda s: (s.x, s.family))
        self.time = 0.0
        self.stats = SystemCPMStats()
        self.wall = {True: 0.0, False: 0.0}
        for at_left in (True, False):
            if not isinstance(self._boundary(at_left), FreeBoundary):
                self.wall[at_left] = self._boundary(at_left).incoming(self._outgoing_at_wall(at_left), 0.0, at_left)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_profile(cls, system: CharacteristicSystem, h0, v0, *, x_left: float, x_right: float,
                     count: int, jumps: tuple[float, ...] = (), **options) -> SystemCPM:
        """Particles of every family at ``count`` uniform positions with the invariants of
        ``h0(x), v0(x)``; each jump location is split with the system's Riemann middle states into
        one wave per family: a shock particle if the Lax condition holds, otherwise a coincident
        pair of that family (a rarefaction fan or a linearly degenerate jump)."""
        xl = check_real("x_left", x_left)
        xr = check_real("x_right", x_right)
        if xl >= xr:
            raise InvalidArgumentError(f"x_left = {x_left} must be below x_right = {x_right}")
        count = check_integer("count", count, minimum=2)
        m = system.families
        grid = np.linspace(xl, xr, count)
        for xj in jumps:
            grid = grid[np.abs(grid - check_real("jump", xj, low=xl, high=xr)) > 1e-12]
        w_grid = system.invariants(np.asarray(h0(grid), dtype=float), np.asarray(v0(grid), dtype=float))
        check_finite_array("initial invariants", w_grid)
        positions = [list(grid) for _ in range(m)]
        values = [list(w_grid[k]) for k in range(m)]
        shocks: list[ShockParticle] = []
        for xj in jumps:
            probe = np.array([xj - 1e-12, xj + 1e-12])
            hs, vs = np.asarray(h0(probe), dtype=float), np.asarray(v0(probe), dtype=float)
            states = [(hs[0], vs[0]), *system.riemann_middle(hs[0], vs[0], hs[1], vs[1]), (hs[1], vs[1])]
            w_states = [system.invariants(np.array([h]), np.array([v]))[:, 0] for h, v in states]
            for k in range(m):
                wl, wr = w_states[k], w_states[k + 1]
                if np.allclose(wl, wr, rtol=0.0, atol=1e-14):
                    continue
                guess = 0.5 * float(system.speeds(wl[:, None])[k, 0] + system.speeds(wr[:, None])[k, 0])
                wls, wrs, sigma = solve_shock(system, k, wl, wr, guess)
                if satisfies_lax(system, k, wls, wrs, sigma):
                    shocks.append(ShockParticle(k, xj, wls, wrs, sigma))
                else:
                    positions[k] += [xj, xj]
                    values[k] += [wl[k], wr[k]]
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

    def _chain(self, k: int, x: list[np.ndarray], shock_x: np.ndarray,
               walls: bool = True) -> tuple[np.ndarray, ...]:
        """Nodes of family ``k``: its particles, every shock (jump in ``w_k``) and a wall node."""
        nx = [x[k]]
        nl = [self.w[k]]
        nr = [self.w[k]]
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
        return px[order], pl[order], pr[order]

    def _invariants_at(self, k: int, x: list[np.ndarray], shock_x: np.ndarray,
                       chains: list[tuple[np.ndarray, ...]]) -> np.ndarray:
        """All invariants at the particles of family ``k`` (own carried, others interpolated)."""
        out = np.empty((self.system.families, x[k].size))
        for j in range(self.system.families):
            if j == k:
                out[j] = self.w[k]
            else:
                cx, cl, cr = chains[j]
                out[j] = interpolate_nodes(cx, cl, cr, cx.size, x[k], 1 if j < k else -1)
        return out

    def _chains(self, x: list[np.ndarray], shock_x: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        return [self._chain(k, x, shock_x) for k in range(self.system.families)]

    def evaluate(self, query: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(h, v)`` of the piecewise-linear invariants at ``query`` (right limits at jumps)."""
        q = check_finite_array("query", query, ndim=1)
        chains = self._chains(self.x, self._shock_x())
        w = np.array([interpolate_nodes(cx, cl, cr, cx.size, q, 1) for cx, cl, cr in chains])
        return self.system.primitive(w)

    def _shock_x(self) -> np.ndarray:
        return np.array([s.x for s in self.shocks], dtype=float)

    def _outgoing_at_wall(self, at_left: bool) -> float:
        """Seed "Boundary Condition": the outgoing invariant interpolated at the wall between the
        last particle inside and the first one that has left."""
        k = 1 - self._incoming_family(at_left) if self.system.families == 2 else 0
        cx, cl, cr = self._chain(k, self.x, self._shock_x(), walls=False)
        edge = np.array([self.x_left if at_left else self.x_right])
        return float(interpolate_nodes(cx, cl, cr, cx.size, edge, 1 if at_left else -1)[0])

    # ------------------------------------------------------------------ shocks
    def _nearest(self, j: int, x: np.ndarray, position: float, left: bool) -> float | None:
        idx = np.searchsorted(x, position, side="left") - 1 if left else np.searchsorted(x, position, "right")
        if left and idx >= 0:
            return float(self.w[j][idx])
        if not left and idx < x.size:
            return float(self.w[j][idx])
        return None

    def _update_shock(self, shock: ShockParticle, x: list[np.ndarray], position: float) -> None:
        """Incoming invariants from the nearest particles, outgoing ones and speed from RH."""
        wl = shock.w_left.copy()
        wr = shock.w_right.copy()
        for j in range(self.system.families):
            if j >= shock.family:
                value = self._nearest(j, x[j], position, left=True)
                wl[j] = wl[j] if value is None else value
            if j <= shock.family:
                value = self._nearest(j, x[j], position, left=False)
                wr[j] = wr[j] if value is None else value
        shock.w_left, shock.w_right, shock.sigma = solve_shock(self.system, shock.family, wl, wr, shock.sigma)

    def _interact(self, old_x: list[np.ndarray], old_shock_x: np.ndarray) -> None:
        """Absorb the shock's own family that reached it; reset other particles that crossed it."""
        resets: list[tuple[int, np.ndarray, ShockParticle, np.ndarray]] = []
        for shock, before in zip(self.shocks, old_shock_x, strict=True):
            for j in range(self.system.families):
                side_old = np.sign(old_x[j] - before)
                side_old[side_old == 0] = np.sign(j - shock.family)
                side_new = np.sign(self.x[j] - shock.x)
                side_new[side_new == 0] = side_old[side_new == 0]
                crossed = side_new != side_old
                if not np.any(crossed):
                    continue
                if j == shock.family:
                    keep = ~crossed
                    self.stats.absorbed += int(crossed.sum())
                    self.x[j], self.w[j], old_x[j] = self.x[j][keep], self.w[j][keep], old_x[j][keep]
                else:
                    resets.append((j, np.flatnonzero(crossed), shock, side_new[crossed]))
        for shock in self.shocks:
            self._update_shock(shock, self.x, shock.x)
        for j, idx, shock, side in resets:
            self.w[j][idx] = np.where(side > 0, shock.w_right[j], shock.w_left[j])
            self.stats.crossings += idx.size

    def _form_shocks(self) -> None:
        """Crossed (or coincident and converging) neighbours of one family become a shock."""
        m = self.system.families
        chains = self._chains(self.x, self._shock_x())
        for k in range(m):
            x = self.x[k]
            if x.size < 2:
                continue
            lam = self.system.speeds(self._invariants_at(k, self.x, self._shock_x(), chains))[k]
            gap = np.diff(x)
            tol = 1e-12 * (1.0 + np.abs(x[1:]))
            hits = np.flatnonzero((gap < -tol) | ((gap <= tol) & (lam[:-1] > lam[1:])))
            taken = np.zeros(x.size, dtype=bool)
            new: list[ShockParticle] = []
            for i in hits:
                if taken[i] or taken[i + 1]:
                    continue
                position = 0.5 * (x[i] + x[i + 1])
                others = [j for j in range(m) if j != k]
                wl = np.empty(m)
                wr = np.empty(m)
                wl[k], wr[k] = self.w[k][i], self.w[k][i + 1]
                for j in others:
                    cx, cl, cr = chains[j]
                    wl[j] = interpolate_nodes(cx, cl, cr, cx.size, np.array([position]), -1)[0]
                    wr[j] = interpolate_nodes(cx, cl, cr, cx.size, np.array([position]), 1)[0]
                shock = ShockParticle(k, position, wl, wr, 0.5 * float(lam[i] + lam[i + 1]))
                shock.w_left, shock.w_right, shock.sigma = solve_shock(self.system, k, wl, wr, shock.sigma)
                if satisfies_lax(self.system, k, shock.w_left, shock.w_right, shock.sigma):
                    taken[i] = taken[i + 1] = True
                    new.append(shock)
            if new:
                self.x[k], self.w[k] = x[~taken], self.w[k][~taken]
                self.shocks.extend(new)
                self.stats.shocks_created += len(new)
        self.shocks.sort(key=lambda s: (s.x, s.family))
        for k in range(m):
            order = np.argsort(self.x[k], kind="stable")
            self.x[k], self.w[k] = self.x[k][order], self.w[k][order]

    def _dissolve_weak_shocks(self) -> None:
        """A shock that fails Lax's condition is replaced by a coincident pair of its family."""
        for shock in list(self.shocks):
            if satisfies_lax(self.system, shock.family, shock.w_left, shock.w_right, shock.sigma):
                continue
            k = shock.family
            self.shocks.remove(shock)
            at = np.searchsorted(self.x[k], shock.x)
            self.x[k] = np.insert(self.x[k], at, [shock.x, shock.x])
            self.w[k] = np.insert(self.w[k], at, [shock.w_left[k], shock.w_right[k]])
