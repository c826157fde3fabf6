"""The block-padded Laplacian of the MPPM solver (no counting pass) against the exact assembly."""

import numpy as np
import pytest

from partflow.arrangements import perturbed_lattice
from partflow.errors import DegenerateNeighbourhoodError, InvalidArgumentError
from partflow.mppm.cavity import CavityCase, setup
from partflow.mppm.impl.diffusion import explicit_diffusion, implicit_diffusion
from partflow.mppm.solver import Settings
from partflow.mppm.time_stepping import explicit_diffusion_limit
from partflow.operators import ROWS_PER_BLOCK, Box, build_operators, padded_laplacian

#: (side, dimension, periodic): 9 whole blocks; a partial last block; fewer rows than one block; 1-D
CLOUDS = [(48, 2, False), (19, 2, False), (13, 2, True), (700, 1, False), (600, 1, True)]


def _cloud(side, dimension, periodic):
    """A jittered lattice, its box and influence radius."""
    pts = perturbed_lattice(side, 0.5, 7, dimension)
    box = Box.unit(dimension, periodic)
    return (np.mod(pts, 1.0) if periodic else np.clip(pts, 0.0, 1.0)), box, 3.1 / side


def _padded(pts, box, r_e, method, margin=1.1, slack=16):
    exact = build_operators(pts, r_e, method=method, box=box, gradient=False).laplacian
    used = padded_laplacian(pts, r_e, method=method, box=box, block_capacity=None).used
    capacity = np.ceil(used * margin).astype(np.int64) + slack
    return exact, padded_laplacian(pts, r_e, method=method, box=box, block_capacity=capacity), used, capacity


@pytest.mark.parametrize("method", ["ps", "sd"])
@pytest.mark.parametrize("cloud", CLOUDS)
def test_padded_rows_are_the_exact_rows_then_zeros(method, cloud):
    pts, box, r_e = _cloud(*cloud)
    exact, padded, used, capacity = _padded(pts, box, r_e, method)
    n = pts.shape[0]
    assert used.size == (n + ROWS_PER_BLOCK - 1) // ROWS_PER_BLOCK and np.array_equal(used, padded.used)
    assert used.sum() == exact.nnz and padded.data.size == capacity.sum() > exact.nnz
    for i in range(n):
        size = exact.indptr[i + 1] - exact.indptr[i]
        row = slice(padded.starts[i], padded.ends[i])
        assert padded.ends[i] - padded.starts[i] == size
        assert np.array_equal(padded.data[row], exact.data[exact.indptr[i]:exact.indptr[i + 1]])
        assert np.array_equal(padded.indices[row], exact.indices[exact.indptr[i]:exact.indptr[i + 1]])
        following = padded.starts[i + 1] if i + 1 < n else padded.data.size
        if (i + 1) % ROWS_PER_BLOCK and i + 1 < n:
            assert following == padded.ends[i]  # only a block's last row is followed by padding
        assert np.all(padded.data[padded.ends[i]:following] == 0.0)
    compact = padded.to_csr()
    for name in ("indptr", "indices", "data"):
        assert np.array_equal(getattr(compact, name), getattr(exact, name))


@pytest.mark.parametrize("method", ["ps", "sd"])
def test_padded_products_agree_bit_for_bit_with_the_exact_matrix(method):
    pts, box, r_e = _cloud(*CLOUDS[0])
    exact, padded, *_ = _padded(pts, box, r_e, method)
    nf = pts.shape[0] - 100  # the last 100 particles play the walls
    layouts = ((exact.indptr[:-1], exact.indptr[1:], exact.indices, exact.data),
               (padded.starts, padded.ends, padded.indices, padded.data))
    values = np.random.default_rng(3).standard_normal((pts.shape[0], 2))
    for a in (1e-5, 5e-5):  # diffusion numbers 0.02 and 0.12
        results = []
        for rows in layouts:
            implicit_out, explicit_out = values[:nf].copy(), values[:nf].copy()
            assert implicit_diffusion(*rows, nf, values, a, 1e-12, 500, implicit_out) > 0
            explicit_diffusion(*rows, nf, values, a, explicit_out)
            results.append((implicit_out, explicit_out))
        assert np.array_equal(results[0][0], results[1][0]) and np.array_equal(results[0][1], results[1][1])
    assert explicit_diffusion_limit(padded, 0.01, rows=nf) == explicit_diffusion_limit(exact, 0.01, rows=nf)


def test_a_block_that_does_not_fit_falls_back_to_the_exact_assembly():
    pts, box, r_e = _cloud(*CLOUDS[0])
    exact, _, used, capacity = _padded(pts, box, r_e, "sd")
    capacity[3] = used[3] - 1  # one entry short
    fallback = padded_laplacian(pts, r_e, method="sd", box=box, block_capacity=capacity)
    assert fallback.data.size == exact.nnz and np.array_equal(fallback.data, exact.data)
    assert np.array_equal(fallback.starts, exact.indptr[:-1]) and np.array_equal(fallback.ends, exact.indptr[1:])
    assert np.array_equal(fallback.used, used)
    tiny = padded_laplacian(pts, r_e, method="sd", box=box, block_capacity=np.ones_like(capacity))
    assert np.array_equal(tiny.data, exact.data)


def test_bad_block_capacity_is_refused_naming_the_entry():
    pts, box, r_e = _cloud(20, 2, False)
    blocks, n = (pts.shape[0] + ROWS_PER_BLOCK - 1) // ROWS_PER_BLOCK, pts.shape[0]
    good = np.full(blocks, 100)
    for bad, message in ((np.full(blocks + 1, 100), "block_capacity"), (np.zeros(blocks), r"block_capacity\[0\] = 0"),
                         (np.r_[good[:-1], 10.5], rf"block_capacity\[{blocks - 1}\] = 10.5"),
                         (np.full(blocks, np.nan), "block_capacity"), (np.ones(blocks, dtype=bool), "dtype bool"),
                         (np.full(blocks, 1e12), rf"integer in \[1, {ROWS_PER_BLOCK * n}\]")):
        with pytest.raises(InvalidArgumentError, match=message):
            padded_laplacian(pts, r_e, method="sd", box=box, block_capacity=bad)


def test_a_degenerate_neighbourhood_is_named_in_the_block_layout():
    x = np.linspace(0.0, 1.0, 20)
    pts = np.column_stack([x, np.full_like(x, 0.5)])
    with pytest.raises(DegenerateNeighbourhoodError, match="singular or ill-conditioned") as info:
        padded_laplacian(pts, 0.3, method="sd", box=Box.unit(2, False), block_capacity=np.array([2000]))
    assert info.value.neighbour_count == np.count_nonzero(np.abs(x - x[info.value.index]) <= 0.3) - 1


def test_the_solver_laplacian_is_the_exact_operator_step_after_step():
    """The stepper sizes each step's blocks from the last one, so from the second step on the
    Laplacian is padded (its arrays are longer than the operator); it stays the exact operator."""
    stepper, state = setup(CavityCase(400.0, 24), Settings(diffusion="sd"))
    for step in range(6):
        cloud = np.concatenate([state.positions, stepper.problem.walls.positions])
        exact = build_operators(cloud, stepper.problem.influence_radius, method="sd", box=stepper.box,
                                gradient=False).laplacian
        laplacian = stepper.laplacian(state.positions)
        assert (laplacian.data.size > exact.nnz) == (step > 0)
        compact = laplacian.to_csr()
        assert np.array_equal(compact.data, exact.data) and np.array_equal(compact.indices, exact.indices)
        stepper.advance(state)
