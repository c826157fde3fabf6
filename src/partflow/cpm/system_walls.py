"""Wall treatment of the system CPM (seed slide "Boundary Condition"). Mixed into
:class:`partflow.cpm.system_cpm.SystemCPM`."""

from __future__ import annotations

import numpy as np

from partflow.cpm.boundaries import FreeBoundary
from partflow.cpm.impl.interpolation import interpolate_nodes


class WallMixin:
    """Wall methods of :class:`~partflow.cpm.system_cpm.SystemCPM`."""

    def _outgoing_at_wall(self, at_left: bool) -> float:
        """Seed "Boundary Condition": the outgoing invariant interpolated at the wall between the
        last particle inside and the first one that has left."""
        k = 1 - self._incoming_family(at_left) if self.system.families == 2 else 0
        cx, cl, cr = self._chain(k, self.x, self.w, self._shock_x(), walls=False)
        edge = np.array([self.x_left if at_left else self.x_right])
        return float(interpolate_nodes(cx, cl, cr, cx.size, edge, 1 if at_left else -1)[0])

    def _walls(self) -> None:
        """Remove particles that left; set the wall nodes; emit particles at the walls.

        A jump that left through the wall during the step (a coincident pair or a shock of the
        outgoing family) is answered by a coincident pair of the incoming family placed where its
        characteristic has travelled since the jump reached the wall; so is a breakpoint of the
        boundary law. Otherwise a particle is emitted at the wall when the gap exceeds
        ``add_spacing``.
        """
        for at_left in (True, False):
            edge = self.x_left if at_left else self.x_right
            bc = self._boundary(at_left)
            outside = [(x < edge) if at_left else (x > edge) for x in self.x]
            leaving = [s for s in self.shocks if (s.x < edge if at_left else s.x > edge)]
            elapsed = None
            if not isinstance(bc, FreeBoundary):
                k_out = 1 - self._incoming_family(at_left)
                x_out, w_out = self.x[k_out], self.w[k_out]
                lam_out = abs(float(self.system.speeds(self._wall_state(at_left, self.wall[at_left])[:, None])
                                    [k_out, 0]))
                gone = np.flatnonzero(outside[k_out])
                for i in gone:
                    j = i + 1 if at_left else i - 1
                    if 0 <= j < x_out.size and abs(x_out[j] - x_out[i]) <= 1e-12 * (1.0 + abs(edge)) \
                            and w_out[i] != w_out[j]:
                        elapsed = abs(x_out[i] - edge) / max(lam_out, 1e-300)
                for shock in leaving:
                    elapsed = abs(shock.x - edge) / max(abs(shock.sigma), 1e-300)
            self.shocks = [s for s in self.shocks if s not in leaving]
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
            old = self.wall[at_left]
            new = bc.incoming(self._outgoing_at_wall(at_left), self.time, at_left)
            self.wall[at_left] = new
            on_break = any(abs(self.time - b) <= 1e-12 * max(1.0, abs(b)) for b in bc.breakpoints)
            if (elapsed is not None or on_break) and new != old:
                lam_in = abs(float(self.system.speeds(self._wall_state(at_left, new)[:, None])[k_in, 0]))
                depth = 0.0 if elapsed is None else elapsed * lam_in
                pair = np.array([new, old] if at_left else [old, new])
                if elapsed is not None:  # the source acted on the pair since it left the wall
                    others = np.tile(self._wall_state(at_left, new)[:, None], (1, 2))
                    pair = self.system.relax(k_in, pair, others, elapsed)
                self._insert(k_in, edge + depth if at_left else edge - depth, list(pair))
                self.stats.emissions += 2
                continue
            x_in = self.x[k_in]
            if x_in.size == 0 or ((x_in[0] - edge) if at_left else (edge - x_in[-1])) > self.add_spacing:
                self._insert(k_in, edge, [new])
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

