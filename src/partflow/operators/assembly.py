"""Particle operators built once per configuration as ``scipy.sparse`` matrices.

``build_operators`` assembles the particle-smoothing (PS) or smoothing-difference (SD)
gradient and Laplacian of a particle cloud (Hwang's slides "Velocity Diffusion" and
"Smoothing difference"). Applying an operator to a field is then one sparse mat-vec.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from partflow.errors import DegenerateNeighbourhoodError, InvalidArgumentError
from partflow.operators.box import Box
from partflow.operators.cloud_checks import (
    MIN_SEPARATION,
    check_entries,
    check_resolution,
    check_separation,
    estimated_entries,
)
from partflow.operators.impl.neighbour_kernels import CHUNK, CellList, count_neighbours
from partflow.operators.impl.operator_kernels import (
    STATUS_OK,
    STATUS_TOO_FEW_NEIGHBOURS,
    operator_indptr,
    particle_smoothing_kernel,
    smoothing_difference_kernel,
)
from partflow.operators.neighbours import _check_cloud, _check_radius, cell_list
from partflow.validation import check_choice, check_finite_array, check_real

METHODS = ("ps", "sd")
#: Largest accepted 1-norm condition number of the scaled SD moment matrix. On periodic
#: perturbed lattices (alpha <= 0.9, r_e = 2.1..4.1 spacings) it stays below 2e4 (measured in
#: tests/unit/test_operators.py); one-sided corner neighbourhoods of bounded lattices reach
#: about 4e7 at alpha ~ 0.8. At 1e8 round-off (eps * kappa ~ 1e-8) starts to corrupt the
#: coefficients, so larger values are rejected as ill-conditioned.
DEFAULT_MAX_CONDITION = 1e8


@dataclass(frozen=True)
class ParticleOperators:
    """Assembled operators of one particle configuration.

    ``laplacian`` and each ``gradient[k]`` are ``(n, n)`` CSR matrices with the diagonal
    first in each row; ``condition_number`` is the 1-norm condition number of each particle's
    scaled SD matrix (``None`` for PS).
    """

    method: str
    r_e: float
    laplacian: sp.csr_matrix | None
    gradient: tuple[sp.csr_matrix, ...] | None
    neighbour_count: np.ndarray
    condition_number: np.ndarray | None

    def apply_laplacian(self, values: np.ndarray) -> np.ndarray:
        """``lap(phi)`` at every particle; ``values`` has shape ``(n,)`` or ``(n, k)``."""
        if self.laplacian is None:
            raise InvalidArgumentError("these operators were built with laplacian=False")
        return self.laplacian @ _check_field(values, self.laplacian.shape[0])

    def apply_gradient(self, values: np.ndarray) -> np.ndarray:
        """``grad(phi)`` at every particle, shape ``(n, d)`` for a field of shape ``(n,)``."""
        if self.gradient is None:
            raise InvalidArgumentError("these operators were built with gradient=False")
        field = _check_field(values, self.gradient[0].shape[0], allow_columns=False)
        return np.stack([g @ field for g in self.gradient], axis=-1)


def _check_field(values: object, n: int, allow_columns: bool = True) -> np.ndarray:
    field = check_finite_array("values", values)
    if field.shape[:1] != (n,) or field.ndim > (2 if allow_columns else 1):
        wanted = f"({n},) or ({n}, k)" if allow_columns else f"({n},)"
        raise InvalidArgumentError(f"values has shape {field.shape}, expected {wanted} (one row per particle)")
    return field


def _raise_degenerate(status: np.ndarray, pts: np.ndarray, counts: np.ndarray, method: str,
                      condition: np.ndarray | None, max_condition: float, r_e: float) -> None:
    bad = np.flatnonzero(status != STATUS_OK)
    if bad.size == 0:
        return
    i = int(bad[0])
    position = tuple(float(v) for v in pts[i])
    d = pts.shape[1]
    needed = 1 if method == "ps" else (2 if d == 1 else 5)
    where = f"particle {i} at {position} ({int(counts[i])} neighbours within r_e = {r_e:g})"
    more = f"; {bad.size - 1} other particle(s) are degenerate too" if bad.size > 1 else ""
    kappa = None if condition is None else float(condition[i])
    if status[i] == STATUS_TOO_FEW_NEIGHBOURS:
        message = (f"{where}: {method.upper()} in {d}-D needs at least {needed} neighbour(s) at distance "
                   f"0 < r < r_e{more}")
    else:
        message = (f"{where}: the SD moment matrix is singular or ill-conditioned, 1-norm condition "
                   f"number {kappa:.3g} > max_condition = {max_condition:.3g}{more}")
    raise DegenerateNeighbourhoodError(message, index=i, position=position,
                                       neighbour_count=int(counts[i]), condition_number=kappa)


def _checked_inputs(positions: object, r_e: object, method: object, box: object, max_condition: object,
                    matrices: int, min_separation: object) -> tuple[str, np.ndarray, float, float, float]:
    """``(method, positions as a checked (n, d) array, r_e, max_condition, min_separation)`` of an assembly
    call of ``matrices`` operators (their memory estimated from an even spread of the particles)."""
    chosen = check_choice("method", method, METHODS)
    if not isinstance(box, Box):
        raise InvalidArgumentError(f"box must be a partflow.operators.Box, got {type(box).__name__}")
    pts = _check_cloud(positions, box, minimum=2)
    radius = _check_radius(r_e, box)
    kappa_max = check_real("max_condition", max_condition, low=1.0)
    fraction = check_real("min_separation", min_separation, low=0.0, high=1.0, high_open=True)
    check_entries(radius, estimated_entries(pts.shape[0], radius, box), pts.shape[0], matrices)
    return chosen, pts, radius, kappa_max, fraction


def _run_kernel(method: str, pts: np.ndarray, radius: float, cells: CellList, op_indptr: np.ndarray, nnz: int,
                laplacian: bool, gradient: bool, kappa_max: float, blocks: np.ndarray, width: int,
                lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None,
                                              np.ndarray]:
    """The PS or SD kernel on ``nnz`` entries in the exact layout (``blocks`` empty) or the block layout
    (:func:`padded_laplacian`); returns indices, Laplacian and gradient data, status, condition
    numbers (SD) and the entries each block used (block layout)."""
    n, d = pts.shape
    op_indices = np.empty(nnz, dtype=np.int32)
    lap_data = np.empty(nnz if laplacian else 0)
    grad_data = np.empty((d, nnz) if gradient else (d, 0))
    status = np.empty(n, dtype=np.int64)
    used = np.zeros(max(blocks.size - 1, 0), dtype=np.int64)
    condition = None
    if method == "ps":
        particle_smoothing_kernel(pts, radius, cells, op_indptr, op_indices, laplacian, gradient, lap_data,
                                  grad_data, status, blocks, width, lengths, used)
    else:
        condition = np.empty(n)
        smoothing_difference_kernel(pts, radius, cells, op_indptr, op_indices, laplacian, gradient, kappa_max,
                                    lap_data, grad_data, condition, status, blocks, width, lengths, used)
    return op_indices, lap_data, grad_data, status, condition, used


def _exact_assembly(method: str, positions: object, pts: np.ndarray, radius: float, box: Box, cells: CellList,
                    laplacian: bool, gradient: bool, kappa_max: float, fraction: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The two-pass assembly (counting pass, then rows at their offsets); raises on a degenerate
    neighbourhood. Returns neighbour counts, row pointers, indices, Laplacian and gradient data and
    the condition numbers (SD). Checks the cloud first (:mod:`partflow.operators.cloud_checks`: the
    spacing rule, the memory of the counted entries, then near-coincidence on the assembled rows)."""
    indptr = count_neighbours(pts, radius, cells)
    counts = np.diff(indptr)
    check_resolution(counts, pts, radius, box)
    op_indptr = operator_indptr(indptr)
    check_entries(radius, float(op_indptr[-1]), pts.shape[0], int(laplacian) + (pts.shape[1] if gradient else 0))
    op_indices, lap_data, grad_data, status, condition, _ = _run_kernel(
        method, pts, radius, cells, op_indptr, int(op_indptr[-1]), laplacian, gradient, kappa_max,
        np.empty(0, dtype=np.int64), 0, np.empty(0, dtype=np.int64))
    check_separation(pts, box, op_indptr[:-1], op_indptr[1:], op_indices, counts, radius, fraction)
    _raise_degenerate(status, np.asarray(positions, dtype=float), counts, method, condition, kappa_max, radius)
    return counts, op_indptr, op_indices, lap_data, grad_data, condition


def build_operators(positions: np.ndarray, r_e: float, *, method: str, box: Box,
                    laplacian: bool = True, gradient: bool = True, max_condition: float = DEFAULT_MAX_CONDITION,
                    min_separation: float = MIN_SEPARATION) -> ParticleOperators:
    """Assemble the PS or SD gradient and Laplacian of the cloud ``positions`` (shape ``(n, d)``).

    PS (Hwang's slide "Velocity Diffusion", with 2d in place of the slide's 4 = 2d for d = 2):
    ``lap_i = 2d/sum(w) sum_j (phi_j - phi_i) w_ij / r_ij^2``,
    ``grad_i = d/sum(w) sum_j (phi_j - phi_i)(r_j - r_i) w_ij / r_ij^2``.
    SD (Hwang's slides "Smoothing difference"): per particle the 2x2 (1-D) or 5x5 (2-D) system
    ``C q = b`` for ``q = (phi_x, phi_y, phi_xx, phi_xy, phi_yy)``.

    The cloud must resolve ``r_e`` particle by particle (at least ``d`` neighbours within ``r_e``),
    hold no near-coincident pair (nearest neighbour at least ``min_separation`` times the local
    spacing, default :data:`~partflow.operators.cloud_checks.MIN_SEPARATION`; 0 skips this check, for a
    caller that keeps its particles apart itself) and fit in memory (estimated before allocating); see
    :mod:`partflow.operators.cloud_checks`.

    Raises :class:`DegenerateNeighbourhoodError` naming the first particle whose neighbourhood
    cannot support the operator, and :class:`InvalidArgumentError` for bad arguments.
    """
    for flag, value in (("laplacian", laplacian), ("gradient", gradient)):
        if not isinstance(value, bool | np.bool_):
            raise InvalidArgumentError(f"{flag} must be True or False, got {value!r}")
    if not (laplacian or gradient):
        raise InvalidArgumentError("at least one of laplacian and gradient must be True")
    dimension = box.dimension if isinstance(box, Box) else 1
    chosen, pts, radius, kappa_max, fraction = _checked_inputs(positions, r_e, method, box, max_condition,
                                                               int(laplacian) + (dimension if gradient else 0),
                                                               min_separation)
    n, d = pts.shape
    counts, op_indptr, op_indices, lap_data, grad_data, condition = _exact_assembly(
        chosen, positions, pts, radius, box, cell_list(pts, radius, box), laplacian, gradient, kappa_max, fraction)

    # scipy may sort a matrix's indices in place, so no two matrices share index arrays.
    matrices: list[sp.csr_matrix] = []
    for data in ([lap_data] if laplacian else []) + ([grad_data[k] for k in range(d)] if gradient else []):
        structure = (op_indices, op_indptr) if not matrices else (op_indices.copy(), op_indptr.copy())
        matrices.append(sp.csr_matrix((data, *structure), shape=(n, n)))
    lap_matrix = matrices.pop(0) if laplacian else None
    return ParticleOperators(
        method=chosen, r_e=radius, laplacian=lap_matrix,
        gradient=tuple(matrices) if gradient else None,
        neighbour_count=counts, condition_number=condition)


#: Rows per block of :func:`padded_laplacian` (the kernels' chunk of rows).
ROWS_PER_BLOCK = CHUNK


class PaddedLaplacian(NamedTuple):
    """:func:`padded_laplacian`'s result: row ``i`` of the operator is ``data[starts[i]:ends[i]]`` in
    columns ``indices[starts[i]:ends[i]]`` (the diagonal first); the arrays hold block padding between
    rows, so they are not handed to scipy (whose in-place clean-ups would merge it); :meth:`to_csr`
    gives the exact CSR matrix. ``used[b]``: the entries block ``b`` needed."""

    starts: np.ndarray
    ends: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    used: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.starts.size, self.starts.size

    def to_csr(self) -> sp.csr_matrix:
        """The operator as a compact ``scipy.sparse`` CSR matrix (a copy, padding left out), equal entry
        for entry to the exact assembly of :func:`build_operators`."""
        lengths = self.ends - self.starts
        indptr = np.concatenate([[0], np.cumsum(lengths)])
        entries = np.repeat(self.starts - indptr[:-1], lengths) + np.arange(indptr[-1])
        return sp.csr_matrix((self.data[entries], self.indices[entries], indptr), shape=self.shape)


def _checked_capacity(block_capacity: object, blocks_count: int, n: int) -> np.ndarray:
    """``block_capacity`` as int64: ``blocks_count`` integers in [1, ROWS_PER_BLOCK * n] (a row holds at
    most n entries)."""
    raw = np.asarray(block_capacity)
    if raw.dtype == bool or raw.dtype.kind not in "iuf":
        raise InvalidArgumentError(f"block_capacity must be an array of integers, got dtype {raw.dtype}")
    capacity = check_finite_array("block_capacity", raw, ndim=1, shape=(blocks_count,))
    top = ROWS_PER_BLOCK * n
    bad = np.flatnonzero((capacity < 1) | (capacity > top) | (capacity != np.round(capacity)))
    if bad.size:
        raise InvalidArgumentError(f"block_capacity[{bad[0]}] = {capacity[bad[0]]:g}; each of the {blocks_count} "
                                   f"entries must be an integer in [1, {top}] (entries of a block of "
                                   f"{ROWS_PER_BLOCK} rows)")
    return capacity.astype(np.int64)


def padded_laplacian(positions: np.ndarray, r_e: float, *, method: str, box: Box, block_capacity: np.ndarray | None,
                     max_condition: float = DEFAULT_MAX_CONDITION,
                     min_separation: float = MIN_SEPARATION) -> PaddedLaplacian:
    """The Laplacian of ``build_operators(positions, r_e, method=method, box=box, gradient=False)``
    assembled without its counting pass, for a caller that rebuilds it every step (the MPPM solver).

    Rows go in blocks of :data:`ROWS_PER_BLOCK`; block ``b`` may fill ``block_capacity[b]`` entries,
    row after row, and the unused tail of each block is stored as explicit zeros in the block's last
    row (column: that row). Each row therefore holds the entries of the exact assembly in the same
    order, then zeros. Returns a :class:`PaddedLaplacian`; its ``used[b]``, the entries block ``b``
    needed, sizes the caller's next call. When ``block_capacity`` is None or a
    block does not fit, the exact two-pass assembly is used (no padding) and ``used`` is taken from
    it. Errors as :func:`build_operators`.
    """
    chosen, pts, radius, kappa_max, fraction = _checked_inputs(positions, r_e, method, box, max_condition, 1,
                                                               min_separation)
    n, blocks_count = pts.shape[0], (pts.shape[0] + ROWS_PER_BLOCK - 1) // ROWS_PER_BLOCK
    cells = cell_list(pts, radius, box)
    if block_capacity is not None:
        capacity = _checked_capacity(block_capacity, blocks_count, n)
        blocks = np.concatenate([[0], np.cumsum(capacity)])
        check_entries(radius, float(blocks[-1]), n, 1)
        width = int(min(capacity.max(), 4 * capacity.max() // ROWS_PER_BLOCK + 64))
        op_indptr = np.empty(n + 1, dtype=np.int64)
        op_indptr[n] = blocks[-1]
        lengths = np.empty(n, dtype=np.int64)
        op_indices, lap_data, _, status, condition, used = _run_kernel(
            chosen, pts, radius, cells, op_indptr, int(blocks[-1]), True, False, kappa_max, blocks, width, lengths)
        if used.min() >= 0:
            check_resolution(lengths, pts, radius, box)
            check_separation(pts, box, op_indptr[:-1], op_indptr[:-1] + lengths + 1, op_indices, lengths, radius,
                              fraction)
            _raise_degenerate(status, np.asarray(positions, dtype=float), lengths, chosen, condition, kappa_max,
                              radius)
            return PaddedLaplacian(op_indptr[:-1], op_indptr[:-1] + lengths + 1, op_indices, lap_data, used)
    _, op_indptr, op_indices, lap_data, _, _ = _exact_assembly(chosen, positions, pts, radius, box, cells, True,
                                                               False, kappa_max, fraction)
    used = np.diff(op_indptr[np.minimum(np.arange(blocks_count + 1) * ROWS_PER_BLOCK, n)])
    return PaddedLaplacian(op_indptr[:-1], op_indptr[1:], op_indices, lap_data, used)


def _apply(positions: np.ndarray, values: np.ndarray, r_e: float, method: str, box: Box | None,
           which: str) -> np.ndarray:
    pts = check_finite_array("positions", positions, ndim=2)
    radius = check_real("r_e", r_e, low=0.0, low_open=True)
    region = box if box is not None else Box.enclosing(pts, margin=radius)
    ops = build_operators(pts, r_e, method=method, box=region,
                          laplacian=which == "laplacian", gradient=which == "gradient")
    return ops.apply_laplacian(values) if which == "laplacian" else ops.apply_gradient(values)


def particle_smoothing_laplacian(positions: np.ndarray, values: np.ndarray, r_e: float,
                                 box: Box | None = None) -> np.ndarray:
    """PS Laplacian of ``values`` at every particle (builds the operator once and applies it)."""
    return _apply(positions, values, r_e, "ps", box, "laplacian")


def particle_smoothing_gradient(positions: np.ndarray, values: np.ndarray, r_e: float,
                                box: Box | None = None) -> np.ndarray:
    """PS gradient of ``values``, shape ``(n, d)``."""
    return _apply(positions, values, r_e, "ps", box, "gradient")


def smoothing_difference_laplacian(positions: np.ndarray, values: np.ndarray, r_e: float,
                                   box: Box | None = None) -> np.ndarray:
    """SD Laplacian of ``values`` at every particle."""
    return _apply(positions, values, r_e, "sd", box, "laplacian")


def smoothing_difference_gradient(positions: np.ndarray, values: np.ndarray, r_e: float,
                                  box: Box | None = None) -> np.ndarray:
    """SD gradient of ``values``, shape ``(n, d)``."""
    return _apply(positions, values, r_e, "sd", box, "gradient")
