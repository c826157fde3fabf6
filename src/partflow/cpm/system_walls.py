"""Wall treatment of the system CPM (Hwang's slide "Boundary Condition"). Mixed into
:class:`partflow.cpm.system_cpm.SystemCPM`."""

from __future__ import annotations

import numpy as np

from partflow.cpm.boundaries import FreeBoundary
from partflow.cpm.impl.interpolation import interpolate_nodes
from partflow.cpm.waves import boundary_wave


class WallMixin:
    """Wall methods of :class:`~partflow.cpm.system_cpm.SystemCPM`."""

    def _outgoing_at_wall(self, at_left: bool) -> float:
        """Hwang's slide "Boundary Condition": the outgoing invariant interpolated at the wall between the
        last particle inside and the first one that has left."""
        k = 1 - self._incoming_family(at_left) if self.system.families == 2 else 0
        cx, cl, cr = self._chain(k, self.x, self.w, self._shock_x(), walls=False)
        edge = np.array([self.x_left if at_left else self.x_right])
        return float(interpolate_nodes(cx, cl, cr, cx.size, edge, 1 if at_left else -1)[0])

    def _walls(self) -> None:
        """Remove particles that left; set the wall nodes; emit particles at the walls.

        A coincident pair of the outgoing family (a jump) that left through the wall during the step
        is answered by a coincident pair of the incoming family placed where its characteristic has
        travelled since the jump reached the wall. At a breakpoint of the boundary law (a sudden
        valve closure) the interior state at the wall and the new condition form the boundary
        Riemann problem, whose wave (a shock particle or a pair) starts at the wall. Otherwise a
        particle is emitted at the wall when the gap exceeds ``add_spacing``. Shocks leave through a
        free end; at a wall with a condition they were reflected before (:meth:`_reflect_shocks`),
        which also set that wall node for this step.
        """
        for at_left in (True, False):
            edge = self.x_left if at_left else self.x_right
            bc = self._boundary(at_left)
            outside = [(x < edge) if at_left else (x > edge) for x in self.x]
            elapsed = None
            if not isinstance(bc, FreeBoundary):
                k_out = 1 - self._incoming_family(at_left)
                x_out, w_out = self.x[k_out], self.w[k_out]
                lam_out = abs(float(self.system.speeds(self._wall_state(at_left, self.wall[at_left])[:, None])
                                    [k_out, 0]))
                for i in np.flatnonzero(outside[k_out]):
                    j = i + 1 if at_left else i - 1
                    if 0 <= j < x_out.size and abs(x_out[j] - x_out[i]) <= 1e-12 * (1.0 + abs(edge)) \
                            and w_out[i] != w_out[j]:
                        elapsed = abs(x_out[i] - edge) / max(lam_out, 1e-300)
            self.shocks = [s for s in self.shocks if not (s.x < edge if at_left else s.x > edge)]
            for k in range(self.system.families):
                idx = np.flatnonzero(outside[k])
                drop = idx[:-1] if at_left else idx[1:]
                if drop.size:
                    keep = np.ones(self.x[k].size, dtype=bool)
                    keep[drop] = False
                    self.x[k], self.w[k] = self.x[k][keep], self.w[k][keep]
            if isinstance(bc, FreeBoundary):
                continue
            k_in = self._incoming_family(at_left)
            if at_left in self._fresh_walls:
                self._fresh_walls.discard(at_left)
            elif any(abs(self.time - b) <= 1e-12 * max(1.0, abs(b)) for b in bc.breakpoints):
                wall, wave = boundary_wave(self.system, self._wall_state(at_left, self.wall[at_left]),
                                           at_left=at_left, **self._imposed(at_left, self.time))
                self.wall[at_left] = float(wall[k_in])
                if wave is not None:
                    self._wave_particles([wave], edge, 0.0)
                    self.stats.emissions += 1 if wave.is_shock else 2
                continue
            else:
                old = self.wall[at_left]
                new = bc.incoming(self._outgoing_at_wall(at_left), self.time, at_left)
                self.wall[at_left] = new
                if elapsed is not None and new != old:
                    lam_in = abs(float(self.system.speeds(self._wall_state(at_left, new)[:, None])[k_in, 0]))
                    depth = elapsed * lam_in
                    pair = np.array([new, old] if at_left else [old, new])
                    others = np.tile(self._wall_state(at_left, new)[:, None], (1, 2))
                    pair = self.system.relax(k_in, pair, others, elapsed)  # the source acted since
                    self._insert(k_in, edge + depth if at_left else edge - depth, list(pair))
                    self.stats.emissions += 2
                    continue
            # the gap from the wall to the nearest node of the entering family's chain (a particle or a
            # shock: a particle is never emitted onto a shock that has just left the wall)
            nodes = np.concatenate([self.x[k_in], self._shock_x()])
            gap = np.min(np.abs(nodes - edge), initial=np.inf)
            if gap > self.add_spacing:
                self._insert(k_in, edge, [self.wall[at_left]])
                self.stats.emissions += 1

    def _wall_state(self, at_left: bool, incoming: float) -> np.ndarray:
        w = np.empty(self.system.families)
        k_in = self._incoming_family(at_left)
        w[k_in] = incoming
        w[1 - k_in] = self._outgoing_at_wall(at_left)
        return w

    def _insert(self, k: int, position: float, values: list[float]) -> None:
        at = np.searchsorted(self.x[k], position, side="left" if position <= self.x_left else "right")
        self.x[k] = np.insert(self.x[k], at, [position] * len(values))
        self.w[k] = np.insert(self.w[k], at, values)

