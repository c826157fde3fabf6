"""Neighbour search by a cell-linked list (counting sort by cell), 1-D and 2-D, bounded or periodic."""

from __future__ import annotations

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.operators.box import Box
from partflow.operators.impl.neighbour_kernels import (
    CellList,
    build_cell_list,
    cell_coordinates,
    counting_sort_by_cell,
    neighbour_csr,
    wrap_periodic,
)
from partflow.validation import check_finite_array, check_real


def _check_cloud(positions: object, box: Box, minimum: int = 1) -> np.ndarray:
    """Positions as a finite (n, d) array that matches ``box``.

    Bounded directions must hold the particles; periodic coordinates are wrapped into
    ``[lower, upper)`` (on a copy), as the kernels' minimum image assumes.
    """
    pts = check_finite_array("positions", positions, ndim=2)
    if pts.shape[1] != box.dimension:
        raise InvalidArgumentError(
            f"positions has {pts.shape[1]} column(s) but the box is {box.dimension}-D; "
            f"expected shape (n, {box.dimension})")
    if pts.shape[0] < minimum:
        raise InvalidArgumentError(f"positions holds {pts.shape[0]} particle(s); at least {minimum} are needed")
    for k in range(box.dimension):
        low, high = pts[:, k].min(), pts[:, k].max()
        if not box.periodic[k] and (low < box.lower[k] or high > box.upper[k]):
            raise InvalidArgumentError(
                f"positions[:, {k}] spans [{low:g}, {high:g}], outside the bounded box range "
                f"[{box.lower[k]:g}, {box.upper[k]:g}]")
    if any(box.periodic):
        pts = wrap_periodic(pts, np.asarray(box.lower), np.asarray(box.upper), np.asarray(box.periodic))
    return pts


def _check_radius(r_e: object, box: Box) -> float:
    radius = check_real("r_e", r_e, low=0.0, low_open=True)
    for k in range(box.dimension):
        if box.periodic[k] and radius >= 0.5 * box.lengths[k]:
            raise InvalidArgumentError(
                f"r_e = {radius:g} must be below half the period {0.5 * box.lengths[k]:g} in periodic direction {k}")
    return radius


def _cells_per_dim(box: Box, r_e: float, count: int) -> np.ndarray:
    """Cells of side >= r_e per direction (the cells of :func:`spatial_order`), capped at about one
    particle per cell.

    Larger cells are always correct (only more candidates are scanned); the cap keeps the cell
    table O(n) however small r_e is.
    """
    cap = max(1, int(np.ceil(count ** (1.0 / box.dimension))))
    return np.minimum(np.maximum(1.0, np.floor(box.lengths / r_e)), cap).astype(np.int64)


#: Neighbour-search cells per r_e: columns (x) at least r_e wide, so a query scans three of them,
#: and rows (y) about r_e/4 high, so the run it scans in each column hugs the disc of radius r_e
#: (about 57 candidates for 30 neighbours; see :mod:`partflow.operators.impl.neighbour_kernels`).
COLUMNS_PER_R_E = 1
ROWS_PER_R_E = 4


def _search_grid(box: Box, r_e: float, count: int) -> np.ndarray:
    """Cells per direction of the neighbour-search grid: columns of width >= r_e/COLUMNS_PER_R_E and
    (2-D) rows of height >= r_e/ROWS_PER_R_E, capped at about 2 cells per particle (any size is
    correct; the cap keeps the cell table O(n) however small r_e is)."""
    side = max(1, int(np.ceil(count ** (1.0 / box.dimension))))
    per_r_e = np.array([COLUMNS_PER_R_E, ROWS_PER_R_E][: box.dimension], dtype=float)
    caps = np.array([side, 2 * side][: box.dimension], dtype=float)
    return np.minimum(np.maximum(1.0, np.floor(box.lengths * per_r_e / r_e)), caps).astype(np.int64)


def cell_list(points: np.ndarray, r_e: float, box: Box) -> CellList:
    """The neighbour-search cell list of ``points`` (already checked by :func:`_check_cloud`) for
    queries of radius ``r_e``; shared by the operator kernels and the MPPM interpolation."""
    return build_cell_list(points, np.asarray(box.lower), box.lengths, np.asarray(box.periodic),
                           _search_grid(box, r_e, points.shape[0]))


def neighbour_lists(positions: np.ndarray, r_e: float, box: Box) -> tuple[np.ndarray, np.ndarray]:
    """Neighbours of every particle within distance ``r_e`` (self excluded), as CSR arrays.

    Returns ``(indptr, indices)``: the neighbours of particle ``i`` are
    ``indices[indptr[i]:indptr[i+1]]``. Periodic directions use the minimum image.
    """
    pts = _check_cloud(positions, box)
    radius = _check_radius(r_e, box)
    return neighbour_csr(pts, radius, np.asarray(box.lower), box.lengths,
                         np.asarray(box.periodic), _search_grid(box, radius, pts.shape[0]))


def spatial_order(positions: np.ndarray, cell_size: float, box: Box) -> np.ndarray:
    """Permutation that sorts particles by cell (row-major), so memory order follows space.

    Apply it as ``positions[order]`` (and to every per-particle field) before building
    operators; neighbour rows then touch nearby memory.
    """
    pts = _check_cloud(positions, box)
    size = check_real("cell_size", cell_size, low=0.0, low_open=True)
    cells = _cells_per_dim(box, size, pts.shape[0])
    coords = cell_coordinates(pts, np.asarray(box.lower), box.lengths, np.asarray(box.periodic), cells)
    key = coords[:, 0] if box.dimension == 1 else coords[:, 0] * cells[1] + coords[:, 1]
    return counting_sort_by_cell(key, int(np.prod(cells)))[0]
