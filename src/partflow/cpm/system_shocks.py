"""Shock particles of the system CPM (Hwang's slides "Shock Particle (1)" and "Removal of a particle").

A ``k``-shock takes its incoming invariants from the nearest nodes on each side (particles or a
neighbouring shock's facing state), solves the Rankine-Hugoniot relation for the outgoing ones
and its speed (the system's shock curves,
:meth:`~partflow.systems.characteristic.CharacteristicSystem.shock_states`), absorbs the family-``k``
particles that reach it, and resets the invariant of other particles that cross it. Mixed into
:class:`partflow.cpm.system_cpm.SystemCPM`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.cpm.impl.interpolation import interpolate_nodes
from partflow.errors import PartflowError
from partflow.systems.characteristic import relative_rankine_hugoniot_residual, satisfies_lax

#: Shocks of different families with no particle between them feed each other (the outgoing state of
#: one is the incoming state of the other, through the particles reset as they cross): the sweeps of
#: :meth:`ShockParticleMixin._interact` are a fixed-point iteration whose contraction factor
#: ``tanh^2(d/4)`` (``d`` the jump in ``h`` of the weaker shock, isothermal system) approaches 1 for
#: strong shocks, so it runs to convergence and raises if ``MAX_SWEEPS`` do not suffice, instead of
#: stopping after a fixed count. Converged: a change below ``SWEEP_TOLERANCE`` relative to the states,
#: or below ``SWEEP_FLOOR`` and no smaller than the sweep before (the contraction has reached the
#: round-off of the Rankine-Hugoniot solves, which wobble by a few ulps of the states).
MAX_SWEEPS = 400
SWEEP_TOLERANCE = 1e-15
SWEEP_FLOOR = 1e-12


@dataclass
class ShockParticle:
    """A ``family``-shock at ``x`` between invariant vectors ``w_left`` and ``w_right``."""

    family: int
    x: float
    w_left: np.ndarray
    w_right: np.ndarray
    sigma: float



class ShockParticleMixin:
    """Shock-particle methods of :class:`~partflow.cpm.system_cpm.SystemCPM`."""

    def _one_sided(self, j: int, x: np.ndarray, w: np.ndarray, index: int, positions: np.ndarray,
                   left: bool) -> float | None:
        """Value of ``w_j`` next to shock ``index`` on one side: the nearer of the closest family-``j``
        particle and the closest other shock (its facing state) on that side."""
        position = positions[index]
        if left:
            i = np.searchsorted(x, position, side="left") - 1
            particle = (x[i], w[i]) if i >= 0 else None
            shock = (positions[index - 1], self.shocks[index - 1].w_right[j]) if index > 0 else None
            pick = max if particle and shock else None
        else:
            i = np.searchsorted(x, position, side="right")
            particle = (x[i], w[i]) if i < x.size else None
            shock = ((positions[index + 1], self.shocks[index + 1].w_left[j])
                     if index + 1 < len(self.shocks) else None)
            pick = min if particle and shock else None
        if pick is not None:
            nearer = pick(particle[0], shock[0])
            return float(shock[1] if nearer == shock[0] else particle[1])
        found = particle or shock
        return None if found is None else float(found[1])

    def _update_shock(self, index: int, x: list[np.ndarray], w: list[np.ndarray], positions: np.ndarray) -> None:
        """Incoming invariants from the nearest nodes, outgoing ones and speed from RH (the solve is
        skipped when the incoming values did not change: the states already satisfy RH)."""
        shock = self.shocks[index]
        wl = shock.w_left.copy()
        wr = shock.w_right.copy()
        for j in range(self.system.families):
            if j >= shock.family:
                value = self._one_sided(j, x[j], w[j], index, positions, left=True)
                wl[j] = wl[j] if value is None else value
            if j <= shock.family:
                value = self._one_sided(j, x[j], w[j], index, positions, left=False)
                wr[j] = wr[j] if value is None else value
        if np.array_equal(wl, shock.w_left) and np.array_equal(wr, shock.w_right):
            return
        shock.w_left, shock.w_right, shock.sigma = self.system.shock_states(shock.family, wl, wr, shock.sigma)

    def _interact(self, old_x: list[np.ndarray], old_shock_x: np.ndarray, x: list[np.ndarray],
                  w: list[np.ndarray], count: bool,
                  paths: tuple[list[np.ndarray], float] | None = None) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Shocks moved from ``old_shock_x`` to their present positions and particles from ``old_x``
        to ``x``: absorb each shock's own family that reached it, update the shock states, and
        reset the invariant of any other particle that crossed it to the value on its new side
        (repeated until the reset values stop changing, so that a reset particle can feed a
        neighbouring shock). With ``paths = (speeds at old_x, dt)`` a particle that crossed a shock
        is placed on its broken path instead of the Heun average across the jump of its speed: to
        the meeting point ``x_s(tau)`` at its old speed, then on at its speed in the state on the new
        side, ``x = x_s(tau) + lambda_new (dt - tau)``."""
        x, w, old_x = list(x), [v.copy() for v in w], list(old_x)
        speeds = None if paths is None else list(paths[0])

        def sides(j: int, shock: ShockParticle, before: float) -> tuple[np.ndarray, np.ndarray]:
            side_old = np.sign(old_x[j] - before)
            side_old[side_old == 0] = np.sign(j - shock.family)
            side_new = np.sign(x[j] - shock.x)
            side_new[side_new == 0] = side_old[side_new == 0]
            return side_old, side_new

        for shock, before in zip(self.shocks, old_shock_x, strict=True):
            k = shock.family
            side_old, side_new = sides(k, shock, before)
            keep = side_new == side_old
            if count:
                self.stats.absorbed += int((~keep).sum())
            x[k], w[k], old_x[k] = x[k][keep], w[k][keep], old_x[k][keep]
            if speeds is not None:
                speeds[k] = speeds[k][keep]
        positions = self._shock_x()
        crossings: list[np.ndarray] = []  # per family: particles that changed side of a shock (first sweep)
        last_change = np.inf
        for sweep in range(MAX_SWEEPS):  # fixed point: reset particles can feed a neighbouring shock
            previous = [np.concatenate([s.w_left, s.w_right]) for s in self.shocks]
            for index in range(len(self.shocks)):
                self._update_shock(index, x, w, positions)
            change = max((float(np.max(np.abs(np.concatenate([s.w_left, s.w_right]) - p)))
                          for s, p in zip(self.shocks, previous, strict=True)), default=0.0)
            scale = max((float(np.max(np.abs(p))) for p in previous), default=0.0)
            for j in range(self.system.families):
                crossed = np.zeros(x[j].size, dtype=bool)
                value = w[j].copy()
                nearest = np.full(x[j].size, np.inf)
                for shock, before in zip(self.shocks, old_shock_x, strict=True):
                    if j == shock.family:
                        continue
                    side_old, side_new = sides(j, shock, before)
                    distance = np.abs(x[j] - shock.x)
                    # without paths: the value on the new side of the crossed shock nearest to the end
                    closer = (side_new != side_old) & (distance < nearest)
                    value[closer] = np.where(side_new[closer] > 0, shock.w_right[j], shock.w_left[j])
                    nearest[closer] = distance[closer]
                    crossed |= side_new != side_old
                if sweep == 0:
                    crossings.append(crossed)
                crossed = crossings[j]
                if paths is not None:
                    for i in np.flatnonzero(crossed):
                        walk = self._broken_path(j, old_x[j][i], speeds[j][i], old_shock_x, paths[1])
                        if walk is not None:
                            x[j][i], value[i] = walk
                change = max(change, float(np.max(np.abs(w[j][crossed] - value[crossed]), initial=0.0)))
                w[j][crossed] = value[crossed]
                if count and sweep == 0:
                    self.stats.crossings += int(crossed.sum())
            if change <= SWEEP_TOLERANCE * (1.0 + scale) or (change <= SWEEP_FLOOR * (1.0 + scale)
                                                                and change >= last_change):
                self.stats.max_sweeps = max(self.stats.max_sweeps, sweep + 1)
                return x, w
            last_change = change
        raise PartflowError(f"the states of neighbouring shock particles did not converge in {MAX_SWEEPS} sweeps "
                            f"at t = {self.time:g} (last change {change:.3g})")

    def _broken_path(self, j: int, x0: float, speed: float, old_shock_x: np.ndarray,
                     dt: float) -> tuple[float, float] | None:
        """End point and value of a family-``j`` particle that starts the step at ``x0`` with ``speed``
        and crosses shocks of other families, each moving on the straight line from ``old_shock_x``
        to its present position: at every meeting (earliest first) it takes the value and the speed
        of the state on the far side, exact for piecewise-constant states (``None`` if it meets none)."""
        t, position, done, value = 0.0, x0, set(), None
        lines = [(i, before, (shock.x - before) / dt) for i, (shock, before)
                 in enumerate(zip(self.shocks, old_shock_x, strict=True)) if shock.family != j]
        while True:
            hit = None
            for i, before, sigma in lines:
                closing = speed - sigma
                if i in done or closing == 0.0:
                    continue
                tau = (before + sigma * t - position) / closing + t  # meeting time from the step start
                if t <= tau <= dt and (hit is None or tau < hit[0]):
                    hit = (tau, i, sigma, closing)
            if hit is None:
                return None if value is None else (position + speed * (dt - t), value)
            tau, i, sigma, closing = hit
            shock = self.shocks[i]
            position, t = old_shock_x[i] + sigma * tau, tau
            state = shock.w_right if closing > 0.0 else shock.w_left
            value, speed = float(state[j]), float(self.system.speeds(state[:, None])[j, 0])
            done.add(i)

    def _form_shocks(self) -> None:
        """Crossed (or coincident and converging) neighbours of one family become a shock."""
        m = self.system.families
        chains = self._chains(self.x, self.w, self._shock_x())
        for k in range(m):
            x = self.x[k]
            if x.size < 2:
                continue
            lam = self.system.speeds(self._invariants_at(k, x, self.w[k], chains))[k]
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
                shock.w_left, shock.w_right, shock.sigma = self.system.shock_states(k, wl, wr, shock.sigma)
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

    def shock_residuals(self) -> list[tuple[float, float, float]]:
        """For every shock particle: the Rankine-Hugoniot residual ``sigma [U] - [F(U)]`` relative to
        the size of its terms, ``max_c |r_c| / (|sigma| (|U_L,c| + |U_R,c|) + |F_L,c| + |F_R,c|)``; the
        Lax margin ``min(lambda_k(L) - sigma, sigma - lambda_k(R)) / (|lambda_k(L)| + |sigma| +
        |lambda_k(R)|)`` (positive when Lax holds); and the state scale ``max(|h|, |v|)`` of its two
        sides (the round-off floor of the residual grows with it: ``U`` is ``e^h``)."""
        out = []
        for shock in self.shocks:
            w = np.array([shock.w_left, shock.w_right]).T
            relative = relative_rankine_hugoniot_residual(self.system, shock.w_left, shock.w_right, shock.sigma)
            lam = self.system.speeds(w)[shock.family]
            margin = min(lam[0] - shock.sigma, shock.sigma - lam[1]) / (abs(lam[0]) + abs(shock.sigma) + abs(lam[1]))
            h, v = self.system.primitive(w)
            out.append((relative, float(margin), float(max(np.max(np.abs(h)), np.max(np.abs(v))))))
        return out

    def _record_shock_residuals(self) -> None:
        """Fold :meth:`shock_residuals` of the present shock particles into the run's statistics."""
        for relative, margin, scale in self.shock_residuals():
            stats = self.stats
            stats.max_rh_residual = max(stats.max_rh_residual, relative)
            stats.min_lax_margin = min(stats.min_lax_margin, margin)
            stats.max_shock_state = max(stats.max_shock_state, scale)
            stats.shock_checks += 1

    # ------------------------------------------------------------------ time stepping
