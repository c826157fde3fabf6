"""Checks of a particle cloud before and after its operators are assembled (:mod:`partflow.operators.assembly`):
the spacing rule on local nearest-neighbour distances, near-coincident particles (PS and SD alike) and
the memory of the operator entries, estimated before they are allocated."""

from __future__ import annotations

import numpy as np

from partflow.errors import DegenerateNeighbourhoodError
from partflow.operators.box import Box
from partflow.operators.impl.separation_kernels import nearest_in_rows
from partflow.validation import check_memory

#: Near-coincident particles: a neighbour closer than this fraction of a particle's local spacing
#: (:func:`local_spacing`) is refused. PS and SD terms grow like ``1/r^2`` (PS returns values of
#: order 1/separation for a smooth field), so such a pair would dominate its rows; the MPPM
#: particle management removes fluid pairs far earlier (closer than half a spacing).
MIN_SEPARATION = 1e-2
#: Bytes an operator entry takes while it is assembled: its column index (4, one copy per matrix),
#: the Laplacian value (8) and the d gradient values (8 each); see :func:`_check_entries`.
INDEX_BYTES = 4
VALUE_BYTES = 8


def local_spacing(counts: np.ndarray, r_e: float, dimension: int) -> np.ndarray:
    """Mean particle spacing around each particle from its neighbour count ``k`` within ``r_e``:
    ``(|B(r_e)| / k)^(1/d)`` with ``|B| = 2 r_e`` in 1-D and ``pi r_e^2`` in 2-D (a lattice of
    spacing ``h`` gives about ``h``; at a bounded edge the half-empty ball makes it larger)."""
    ball = 2.0 * r_e if dimension == 1 else np.pi * r_e * r_e
    return (ball / np.maximum(counts, 1)) ** (1.0 / dimension)


def _distance_to(pts: np.ndarray, i: int, box: Box) -> np.ndarray:
    """Distances from particle ``i`` to every particle (minimum image in periodic directions)."""
    delta = pts - pts[i]
    lengths = box.lengths
    for k in range(box.dimension):
        if box.periodic[k]:
            delta[:, k] -= lengths[k] * np.round(delta[:, k] / lengths[k])
    return np.hypot.reduce(delta, axis=1) if box.dimension > 1 else np.abs(delta[:, 0])


def check_resolution(counts: np.ndarray, pts: np.ndarray, r_e: float, box: Box) -> None:
    """Spacing rule on local nearest-neighbour distances: every particle needs at least ``d``
    neighbours within ``r_e`` (1-D: one, 2-D: two), i.e. ``r_e`` must exceed each particle's distance to
    its ``d``-th nearest neighbour. On any lattice of spacing ``h`` (periodic, or bounded with its edges
    and corners) that distance is ``h``, so there the rule is ``r_e > h``; a clustered cloud is judged
    particle by particle, not by its mean spacing (box measure / n). Raises
    :class:`DegenerateNeighbourhoodError` naming the first particle that fails and the smallest
    ``r_e`` that would pass there."""
    d = box.dimension
    bad = np.flatnonzero(counts < d)
    if bad.size == 0:
        return
    i = int(bad[0])
    distances = np.sort(_distance_to(pts, i, box))
    needed = float(distances[d]) if distances.size > d else float("inf")  # distances[0] is the particle itself
    _refuse(i, pts, counts, bad.size, f"particle {i} at {_at(pts, i)} ({int(counts[i])} neighbours within r_e = "
            f"{r_e:g}): r_e must exceed its distance to its {'nearest' if d == 1 else 'second-nearest'} neighbour "
            f"(the local spacing); allowed range there ({needed:g}, inf) (typically 2 to 4 local spacings)")


def _at(pts: np.ndarray, i: int) -> tuple[float, ...]:
    return tuple(float(v) for v in pts[i])


def _refuse(i: int, pts: np.ndarray, counts: np.ndarray, failing: int, message: str) -> None:
    """Raise :class:`DegenerateNeighbourhoodError` for particle ``i``, the first of ``failing``."""
    more = f"; {failing - 1} other particle(s) fail too" if failing > 1 else ""
    raise DegenerateNeighbourhoodError(message + more, index=i, position=_at(pts, i), neighbour_count=int(counts[i]))


def check_separation(pts: np.ndarray, box: Box, starts: np.ndarray, ends: np.ndarray, indices: np.ndarray,
                      counts: np.ndarray, r_e: float, fraction: float) -> None:
    """Refuse near-coincident particles, PS and SD alike: each particle's nearest neighbour must lie at
    least ``fraction`` (default :data:`MIN_SEPARATION`; 0 skips the check) times its
    :func:`local_spacing` away (read off the assembled rows: about 7 ns per entry)."""
    if fraction == 0.0:
        return
    nearest = nearest_in_rows(pts, starts, ends, indices, box.lengths, np.asarray(box.periodic))
    floor = fraction * local_spacing(counts, r_e, box.dimension)
    bad = np.flatnonzero(nearest < floor)
    if bad.size == 0:
        return
    i = int(bad[0])
    j = int(np.argmin(np.where(np.arange(pts.shape[0]) == i, np.inf, _distance_to(pts, i, box))))
    _refuse(i, pts, counts, bad.size, f"particle {i} at {_at(pts, i)} is {nearest[i]:.3g} from particle {j} at "
            f"{_at(pts, j)}, below min_separation = {fraction:g} of the local spacing {floor[i] / fraction:.3g}: "
            "near-coincident particles make PS and SD terms of order 1/separation; remove or merge one of them")


def check_entries(r_e: float, entries: float, n: int, matrices: int) -> None:
    """Refuse, before allocating them, ``matrices`` operators of ``entries`` entries each that need more
    memory than :func:`partflow.validation.check_memory` allows (the influence radius sets their size)."""
    check_memory("r_e", r_e, entries * matrices * (INDEX_BYTES + VALUE_BYTES),
                 f"{entries:.3g} operator entries per matrix ({n} particles, {matrices} matrices; typically r_e is "
                 "2 to 4 particle spacings)")


def estimated_entries(n: int, r_e: float, box: Box) -> float:
    """Entries of the operators of ``n`` particles spread evenly over ``box``: ``n (1 + k)`` with ``k``
    the expected neighbours within ``r_e``, ``n |B(r_e)| / |box|`` (at most ``n - 1``). A clustered cloud
    has more; :func:`partflow.operators.assembly.build_operators` checks the exact count before allocating."""
    ball = 2.0 * r_e if box.dimension == 1 else np.pi * r_e * r_e
    return n * (1.0 + min(n - 1.0, n * ball / float(np.prod(box.lengths))))
