"""The block-padded Laplacian of the MPPM solver (no counting pass) against the exact assembly."""

import numpy as np
import pytest

from partflow.arrangements import perturbed_lattice
from partflow.errors import DegenerateNeighbourhoodError, InvalidArgumentError
from partflow.mppm.cavity import CavityCase, setup
from partflow.mppm.impl.diffusion import explicit_diffusion, implicit_diffusion
from partflow.mppm.solver import Settings
from partflow.operators import ROWS_PER_BLOCK, Box, build_operators, padded_laplacian


def _cloud(side=48):
    """A jittered side x side cloud (several blocks of rows) and its influence radius."""
    return np.clip(perturbed_lattice(side, 0.5, 7, 2), 0.0, 1.0), 3.1 / side


def _padded(pts, re, method, margin=1.1, slack=16):
    exact = build_operators(pts, re, method=method, box=Box.unit(2, False), gradient=False).laplacian
    used = padded_laplacian(pts, re, method=method, box=Box.unit(2, False), block_capacity=None).used
    capacity = np.ceil(used * margin).astype(np.int64) + slack
    padded = padded_laplacian(pts, re, method=method, box=Box.unit(2, False), block_capacity=capacity)
    return exact, padded, used, capacity


@pytest.mark.parametrize("method", ["ps", "sd"])
def test_padded_rows_are_the_exact_rows_then_zeros(method):
    pts, re = _cloud()
    exact, padded, used, capacity = _padded(pts, re, method)
    matrix = padded.matrix
    blocks = (pts.shape[0] + ROWS_PER_BLOCK - 1) // ROWS_PER_BLOCK
    assert blocks > 4 and np.array_equal(used, padded.used)
    assert used.sum() == exact.nnz and matrix.nnz == capacity.sum() > exact.nnz
    for i in range(pts.shape[0]):
        a, b = slice(exact.indptr[i], exact.indptr[i + 1]), slice(matrix.indptr[i], matrix.indptr[i + 1])
        size = a.stop - a.start
        assert np.array_equal(matrix.data[b][:size], exact.data[a])
        assert np.array_equal(matrix.indices[b][:size], exact.indices[a])
        assert padded.row_ends[i] == b.start + size
        tail = slice(b.start + size, b.stop)
        if (i + 1) % ROWS_PER_BLOCK and i + 1 < pts.shape[0]:
            assert tail.stop == tail.start  # only a block's last row carries the padding
        assert np.all(matrix.data[tail] == 0.0) and np.all(matrix.indices[tail] == i)
    assert np.array_equal(matrix.toarray(), exact.toarray())


@pytest.mark.parametrize("method", ["ps", "sd"])
def test_padded_products_agree_bit_for_bit_with_the_exact_matrix(method):
    pts, re = _cloud()
    exact, padded, *_ = _padded(pts, re, method)
    nf = pts.shape[0] - 100  # the last 100 particles play the walls
    layouts = ((exact.indptr[:-1], exact.indptr[1:], exact.indices, exact.data),
               (padded.matrix.indptr[:-1], padded.row_ends, padded.matrix.indices, padded.matrix.data))
    values = np.random.default_rng(3).standard_normal((pts.shape[0], 2))
    for a in (1e-5, 5e-5):  # diffusion numbers 0.02 and 0.12
        results = []
        for rows in layouts:
            implicit_out, explicit_out = values[:nf].copy(), values[:nf].copy()
            assert implicit_diffusion(*rows, nf, values, a, 1e-12, 500, implicit_out) > 0
            explicit_diffusion(*rows, nf, values, a, explicit_out)
            results.append((implicit_out, explicit_out))
        assert np.array_equal(results[0][0], results[1][0]) and np.array_equal(results[0][1], results[1][1])


def test_a_block_that_does_not_fit_falls_back_to_the_exact_assembly():
    pts, re = _cloud()
    exact, _, used, capacity = _padded(pts, re, "sd")
    capacity[3] = used[3] - 1  # one entry short
    fallback = padded_laplacian(pts, re, method="sd", box=Box.unit(2, False), block_capacity=capacity)
    matrix = fallback.matrix
    assert matrix.nnz == exact.nnz and np.array_equal(matrix.data, exact.data)
    assert np.array_equal(matrix.indptr, exact.indptr) and np.array_equal(fallback.used, used)
    assert np.array_equal(fallback.row_ends, exact.indptr[1:])
    tiny = padded_laplacian(pts, re, method="sd", box=Box.unit(2, False), block_capacity=np.ones_like(capacity))
    assert np.array_equal(tiny.matrix.data, exact.data)


def test_bad_block_capacity_is_refused():
    pts, re = _cloud(20)
    blocks = (pts.shape[0] + ROWS_PER_BLOCK - 1) // ROWS_PER_BLOCK
    for bad in (np.full(blocks + 1, 100), np.zeros(blocks), np.full(blocks, 10.5), np.full(blocks, np.nan)):
        with pytest.raises(InvalidArgumentError, match="block_capacity"):
            padded_laplacian(pts, re, method="sd", box=Box.unit(2, False), block_capacity=bad)


def test_a_degenerate_neighbourhood_is_named_in_the_block_layout():
    x = np.linspace(0.0, 1.0, 20)
    pts = np.column_stack([x, np.full_like(x, 0.5)])
    with pytest.raises(DegenerateNeighbourhoodError, match="singular or ill-conditioned") as info:
        padded_laplacian(pts, 0.3, method="sd", box=Box.unit(2, False), block_capacity=np.array([2000]))
    assert info.value.neighbour_count == np.count_nonzero(np.abs(x - x[info.value.index]) <= 0.3) - 1


def test_the_solver_laplacian_is_the_exact_operator_step_after_step():
    """The stepper sizes each step's blocks from the last one (padded from the second step on); the
    matrix stays the exact operator."""
    stepper, state = setup(CavityCase(400.0, 24), Settings(diffusion="sd"))
    for _ in range(6):
        cloud = np.concatenate([state.positions, stepper.problem.walls.positions])
        exact = build_operators(cloud, stepper.problem.influence_radius, method="sd", box=stepper.box,
                                gradient=False).laplacian
        assert np.array_equal(stepper.laplacian(state.positions).matrix.toarray(), exact.toarray())
        stepper.advance(state)
