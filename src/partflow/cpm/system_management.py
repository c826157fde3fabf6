"""Particle management and diagnostics of the system CPM (Hwang's slide "Particle Management"). Mixed into
:class:`partflow.cpm.system_cpm.SystemCPM`."""

from __future__ import annotations

import numpy as np

from partflow.cpm.impl.interpolation import interpolate_nodes


class ManagementMixin:
    """Additions, merges and the conserved integrals of :class:`~partflow.cpm.system_cpm.SystemCPM`."""

    def _manage(self) -> None:
        """Hwang's slide "Particle Management": a particle at the midpoint of every gap of a family's chain wider
        than ``add_spacing`` (value: the mean of the facing node values, so a gap next to a shock or
        between two waves fills with the state there), and merges of neighbours closer than
        ``merge_spacing`` whose values differ by at most ``merge_jump`` (never across a shock, never a
        member of a coincident pair): of the two, the one whose removal changes the interpolant
        least is removed (:meth:`_removal_deviation`), so that a kink such as the edge of a fan
        stays where it is; a particle in a linear stretch is removed exactly."""
        sx = self._shock_x()
        for k in range(self.system.families):
            cx, cl, cr = self._chain(k, self.x, self.w, sx)
            gap = np.diff(cx)
            wide = np.flatnonzero(gap > self.add_spacing)
            if wide.size:
                mids = cx[wide] + 0.5 * gap[wide]
                vals = 0.5 * (cr[wide] + cl[wide + 1])
                self.x[k] = np.concatenate([self.x[k], mids])
                self.w[k] = np.concatenate([self.w[k], vals])
                order = np.argsort(self.x[k], kind="stable")
                self.x[k], self.w[k] = self.x[k][order], self.w[k][order]
                self.stats.additions += wide.size
            x, w = self.x[k], self.w[k]
            gaps = np.diff(x)
            in_jump = np.zeros(x.size, dtype=bool)  # members of a coincident pair carry a jump
            pair = np.flatnonzero((gaps <= 1e-12 * (1.0 + np.abs(x[1:]))) & (np.diff(w) != 0.0))
            in_jump[pair] = in_jump[pair + 1] = True
            close = (gaps < self.merge_spacing) & (np.abs(np.diff(w)) <= self.merge_jump) \
                & ~in_jump[:-1] & ~in_jump[1:]
            if np.any(close):
                first = np.flatnonzero(close)
                first = first[np.concatenate([[True], np.diff(first) > 1])]
                if sx.size:  # never merge across a shock
                    lo = np.searchsorted(sx, x[first], side="right")
                    hi = np.searchsorted(sx, x[first + 1], side="left")
                    first = first[lo == hi]
                deviation = self._removal_deviation(k, sx)
                drop = np.where(deviation[first] <= deviation[first + 1], first, first + 1)
                keep = np.ones(x.size, dtype=bool)
                keep[drop] = False
                self.x[k], self.w[k] = x[keep], w[keep]
                self.stats.merges += first.size

    def _removal_deviation(self, k: int, shock_x: np.ndarray) -> np.ndarray:
        """For each particle of family ``k``: ``|w_j - L_j|``, where ``L_j`` is the line between the
        facing values of its neighbours in the chain at ``x_j`` (how much the interpolant changes
        when the particle is removed; ``inf`` for an end node or one coincident with a neighbour)."""
        cx, cl, cr, order = self._chain(k, self.x, self.w, shock_x, with_order=True)
        out = np.full(self.x[k].size, np.inf)
        inner = np.arange(1, cx.size - 1)
        inner = inner[order[inner] < self.x[k].size]
        span = cx[inner + 1] - cx[inner - 1]
        ok = (cx[inner] - cx[inner - 1] > 0.0) & (cx[inner + 1] - cx[inner] > 0.0)
        inner, span = inner[ok], span[ok]
        theta = (cx[inner] - cx[inner - 1]) / span
        line = (1.0 - theta) * cr[inner - 1] + theta * cl[inner + 1]
        out[order[inner]] = np.abs(cl[inner] - line)
        return out

    def particle_count(self) -> int:
        """Regular plus shock particles."""
        return sum(x.size for x in self.x) + len(self.shocks)

    def integrals(self) -> tuple[float, float]:
        """Mass ``int e^h dx`` and momentum ``int e^h v dx`` of the interpolant over the domain,
        exact for piecewise-linear ``h`` and ``v`` between all nodes."""
        chains = self._chains(self.x, self.w, self._shock_x())
        cuts = np.unique(np.concatenate([c[0] for c in chains] + [[self.x_left, self.x_right]]))
        cuts = cuts[(cuts >= self.x_left) & (cuts <= self.x_right)]
        a, b = cuts[:-1], cuts[1:]
        wa = np.array([interpolate_nodes(cx, cl, cr, cx.size, a, 1) for cx, cl, cr in chains])
        wb = np.array([interpolate_nodes(cx, cl, cr, cx.size, b, -1) for cx, cl, cr in chains])
        ha, va = self.system.primitive(wa)
        hb, vb = self.system.primitive(wb)
        d = hb - ha
        small = np.abs(d) < 1e-6
        safe = np.where(small, 1.0, d)
        e1 = np.where(small, 1.0 + d / 2 + d * d / 6, np.expm1(safe) / safe)
        e2 = np.where(small, 0.5 + d / 3 + d * d / 8, (np.exp(safe) * (safe - 1.0) + 1.0) / (safe * safe))
        length = b - a
        mass = np.sum(length * np.exp(ha) * e1)
        momentum = np.sum(length * np.exp(ha) * (va * e1 + (vb - va) * e2))
        return float(mass), float(momentum)
