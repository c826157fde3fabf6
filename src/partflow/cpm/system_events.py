"""Shock-shock and shock-wall interactions of the system CPM, the front-tracking way (Hwang's slide "Shock
Particle (1)", "Boundary Condition" and "Particle Trajectory").

The time step ends where two neighbouring shock particles meet (``sigma_left > sigma_right``: a
head-on collision or one shock overtaking another) or where a shock reaches a wall with a
condition (reservoir or valve). At a meeting the middle state between the two shocks has
vanished; the states that remain on either side, ``W_L`` of the left shock and ``W_R`` of the
right one, form a new Riemann problem, whose waves (:func:`~partflow.cpm.waves.riemann_waves`)
replace the two shocks: shock particles, or coincident pairs that open into fans. At a wall the
interior state behind the shock and the wall condition form the boundary Riemann problem
(:func:`~partflow.cpm.waves.boundary_wave`), whose wave of the entering family is the reflected
wave and whose wall state becomes the wall node. Should a meeting be detected only after the
shocks have crossed (by ``d``) the event is dated back by ``d / (sigma_L - sigma_R)`` and the new
waves are advanced from it. Mixed into :class:`partflow.cpm.system_cpm.SystemCPM`.
"""

from __future__ import annotations

import numpy as np

from partflow.cpm.boundaries import FreeBoundary, HeadBoundary
from partflow.cpm.system_shocks import ShockParticle
from partflow.cpm.waves import Wave, boundary_wave, riemann_waves
from partflow.errors import PartflowError


class EventMixin:
    """Event methods of :class:`~partflow.cpm.system_cpm.SystemCPM`."""

    def _event_tolerance(self) -> float:
        return 1e-11 * (self.x_right - self.x_left)

    def _event_time(self) -> float:
        """Time to the next meeting of two neighbouring shocks or of a shock with a wall that has a
        condition, at the present shock speeds (``inf`` if none approaches)."""
        first = np.inf
        for a, b in zip(self.shocks, self.shocks[1:], strict=False):
            if a.sigma > b.sigma and b.x > a.x:
                first = min(first, (b.x - a.x) / (a.sigma - b.sigma))
        for at_left in (True, False):
            if isinstance(self._boundary(at_left), FreeBoundary):
                continue
            edge = self.x_left if at_left else self.x_right
            for s in self.shocks:
                distance = s.x - edge if at_left else edge - s.x
                speed = -s.sigma if at_left else s.sigma
                if speed > 0.0 and distance > 0.0:
                    first = min(first, distance / speed)
        return first

    def _wave_particles(self, waves: list[Wave], origin: float, elapsed: float) -> None:
        """Emit ``waves`` from ``origin``, advanced by ``elapsed``: shock particles at
        ``origin + sigma elapsed``, pairs with each member at its own characteristic speed."""
        for wave in waves:
            if wave.is_shock:
                self.shocks.append(ShockParticle(wave.family, origin + wave.sigma * elapsed, wave.w_left.copy(),
                                                 wave.w_right.copy(), wave.sigma))
                self.stats.shocks_created += 1
                continue
            k = wave.family
            lam = self.system.speeds(np.array([wave.w_left, wave.w_right]).T)[k]
            self._insert_sorted(k, origin + lam * elapsed, np.array([wave.w_left[k], wave.w_right[k]]))
        self.shocks.sort(key=lambda s: (s.x, s.family))

    def _insert_sorted(self, k: int, positions: np.ndarray, values: np.ndarray) -> None:
        x = np.concatenate([self.x[k], positions])
        w = np.concatenate([self.w[k], values])
        order = np.argsort(x, kind="stable")
        self.x[k], self.w[k] = x[order], w[order]

    def _drop_between(self, lo: float, hi: float, *, inclusive: bool) -> None:
        """Remove the regular particles of every family inside ``(lo, hi)`` (``[lo, hi]`` if inclusive)."""
        for k in range(self.system.families):
            x = self.x[k]
            inside = (x >= lo) & (x <= hi) if inclusive else (x > lo) & (x < hi)
            if np.any(inside):
                self.x[k], self.w[k] = x[~inside], self.w[k][~inside]

    def _resolve_collisions(self) -> None:
        """Replace every pair of neighbouring shocks that has met (gap below the tolerance while
        approaching, or crossed) by the waves of the Riemann problem between their outer states."""
        tol = self._event_tolerance()
        for _ in range(4 * len(self.shocks) + 4):
            hit = next((i for i, (a, b) in enumerate(zip(self.shocks, self.shocks[1:], strict=False))
                        if b.x < a.x or (b.x - a.x <= tol and a.sigma > b.sigma)), None)
            if hit is None:
                return
            a, b = self.shocks[hit], self.shocks[hit + 1]
            closing = max(a.sigma - b.sigma, 1e-300)
            elapsed = max(a.x - b.x, 0.0) / closing
            origin = a.x - a.sigma * elapsed if elapsed > 0.0 else 0.5 * (a.x + b.x)
            waves = riemann_waves(self.system, a.w_left, b.w_right)
            del self.shocks[hit:hit + 2]
            self._drop_between(min(a.x, b.x), max(a.x, b.x), inclusive=False)
            self._wave_particles(waves, origin, elapsed)
            self.stats.collisions += 1
            self.events.append(("collision", self.time - elapsed, origin))
        raise PartflowError(f"shock collisions did not resolve at t = {self.time:g}")

    def _imposed(self, at_left: bool, t: float) -> dict[str, float]:
        bc = self._boundary(at_left)
        return {"head": float(bc.head(t))} if isinstance(bc, HeadBoundary) else {"velocity": float(bc.velocity(t))}

    def _reflect_shocks(self) -> None:
        """Shocks that reached a wall with a condition (within the tolerance, or beyond it) are
        replaced by the reflected wave of the boundary Riemann problem from the state behind them
        (dated back to the arrival); the particles ahead of the shock are dropped."""
        tol = self._event_tolerance()
        for at_left in (True, False):
            if isinstance(self._boundary(at_left), FreeBoundary):
                continue
            edge = self.x_left if at_left else self.x_right
            for shock in list(self.shocks):
                beyond = (edge - shock.x) if at_left else (shock.x - edge)
                speed = -shock.sigma if at_left else shock.sigma
                if speed <= 0.0 or beyond < -tol:
                    continue
                elapsed = max(beyond, 0.0) / speed
                inside = shock.w_right if at_left else shock.w_left
                wall, wave = boundary_wave(self.system, inside, at_left=at_left,
                                           **self._imposed(at_left, self.time - elapsed))
                self.shocks.remove(shock)
                if at_left:  # the particles ahead of the shock belong to the state it ran into
                    self._drop_between(-np.inf, max(shock.x, edge), inclusive=True)
                else:
                    self._drop_between(min(shock.x, edge), np.inf, inclusive=True)
                self.wall[at_left] = float(wall[self._incoming_family(at_left)])
                self._fresh_walls.add(at_left)
                if wave is not None:
                    self._wave_particles([wave], edge, elapsed)
                self.stats.reflections += 1
                self.events.append(("reflection", self.time - elapsed, edge))
