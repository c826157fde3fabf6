"""The fast kernels against plain references: column-slice neighbour search, vectorised PS/SD
assembly, BiCGSTAB diffusion, weighted interpolation and the close-pair test (issue 3)."""

import numba
import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.spatial import cKDTree

import partflow.operators.neighbours as neighbours
from partflow.arrangements import perturbed_lattice
from partflow.errors import InvalidArgumentError
from partflow.mppm.impl.diffusion import PARALLEL_ROWS, implicit_diffusion
from partflow.mppm.impl.kernels import bin_particles, later_of_close_pairs
from partflow.mppm.interpolation import cell_grid, interpolate_to_points
from partflow.mppm.time_stepping import explicit_diffusion_limit
from partflow.operators import DEFAULT_MAX_CONDITION, Box, build_operators, neighbour_lists, spatial_order
from partflow.operators.impl.moment_inverse import sd_inverse_2d
from partflow.operators.impl.neighbour_kernels import wrap_periodic


def _as_sets(indptr, indices):
    return [set(indices[indptr[i]:indptr[i + 1]].tolist()) for i in range(indptr.size - 1)]


@pytest.mark.parametrize("grid", [(1, 1), (1, 4), (2, 4), (3, 8)])
@pytest.mark.parametrize("dimension", [1, 2])
@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("r_e", [0.03, 0.2, 0.45])
def test_every_search_grid_finds_the_kdtree_neighbours(monkeypatch, grid, dimension, periodic, r_e):
    monkeypatch.setattr(neighbours, "COLUMNS_PER_R_E", grid[0])
    monkeypatch.setattr(neighbours, "ROWS_PER_R_E", grid[1])
    rng = np.random.default_rng(17)
    pts = rng.random((300 if dimension == 2 else 100, dimension))
    indptr, indices = neighbour_lists(pts, r_e, Box.unit(dimension, periodic))
    tree = cKDTree(pts, boxsize=1.0 if periodic else None)
    assert _as_sets(indptr, indices) == [set(p) - {i} for i, p in enumerate(tree.query_ball_point(pts, r_e))]


def _reference_rows(pts, r_e, box, method):
    """Dense PS/SD Laplacian and gradients, particle by particle with numpy (the seed's formulas)."""
    n, d = pts.shape
    lengths = box.lengths
    tree = cKDTree(pts - np.asarray(box.lower), boxsize=lengths if all(box.periodic) else None)
    lap = np.zeros((n, n))
    grad = np.zeros((d, n, n))
    kappa = np.full(n, np.nan)
    for i in range(n):
        j = np.array(sorted(set(tree.query_ball_point(pts[i] - np.asarray(box.lower), r_e)) - {i}))
        delta = pts[j] - pts[i]
        for k in range(d):
            if box.periodic[k]:
                delta[:, k] -= lengths[k] * np.round(delta[:, k] / lengths[k])
        rho = np.sqrt((delta ** 2).sum(axis=1)) / r_e
        w = np.where((rho > 0) & (rho < 1), 1.0 / np.where(rho > 0, rho, 1.0) - 1.0, 0.0)
        if method == "ps":
            lap[i, j] = 2 * d / w.sum() * w / (rho * r_e) ** 2
            for k in range(d):
                grad[k, i, j] = d / w.sum() * w * delta[:, k] / (rho * r_e) ** 2
        else:
            x = delta[:, 0] / r_e
            y = delta[:, 1] / r_e if d == 2 else np.zeros_like(x)
            g2, g4 = w / rho ** 2, w / rho ** 4
            if d == 2:
                tests = np.array([x * g2, y * g2, x * x * g4, x * y * g4, y * y * g4])
                moments = np.array([x, y, x * x / 2, x * y, y * y / 2])
            else:
                tests, moments = np.array([x * g2, x * x * g4]), np.array([x, x * x / 2])
            cmat = tests @ moments.T
            inverse = np.linalg.inv(cmat)
            kappa[i] = np.linalg.cond(cmat, 1)
            lap[i, j] = ((inverse[2] + inverse[4]) if d == 2 else inverse[1]) @ tests / r_e ** 2
            for k in range(d):
                grad[k, i, j] = inverse[k] @ tests / r_e
        lap[i, i] = -lap[i].sum()
        for k in range(d):
            grad[k, i, i] = -grad[k, i].sum()
    return lap, grad, kappa


@pytest.mark.parametrize("method", ["ps", "sd"])
@pytest.mark.parametrize("dimension", [1, 2])
@pytest.mark.parametrize("periodic", [False, True])
def test_assembly_matches_the_dense_reference(method, dimension, periodic):
    side = 12 if dimension == 2 else 40
    pts = perturbed_lattice(side, 0.3, 2, dimension)
    if not periodic:
        pts = np.clip(pts, 0.0, 1.0)
    box = Box.unit(dimension, periodic)
    pts = np.mod(pts, 1.0) if periodic else pts
    r_e = 3.1 / side
    ops = build_operators(pts, r_e, method=method, box=box)
    lap, grad, kappa = _reference_rows(pts, r_e, box, method)
    scale = np.abs(lap).max(axis=1, keepdims=True)
    np.testing.assert_allclose(ops.laplacian.toarray() / scale, lap / scale, rtol=0, atol=1e-12)
    for k in range(dimension):
        gscale = np.abs(grad[k]).max(axis=1, keepdims=True)
        np.testing.assert_allclose(ops.gradient[k].toarray() / gscale, grad[k] / gscale, rtol=0, atol=1e-12)
    if method == "sd":
        np.testing.assert_allclose(ops.condition_number, kappa, rtol=1e-9)


def _sd_moment_matrix_of(x, y):
    """The SD matrix of neighbours at (x, y) (in units of r_e, inside the unit disc)."""
    rho = np.hypot(x, y)
    g2 = (1.0 / rho - 1.0) / rho ** 2
    g4 = g2 / rho ** 2
    tests = np.array([x * g2, y * g2, x * x * g4, x * y * g4, y * y * g4])
    return tests @ np.array([x, y, x * x / 2, x * y, y * y / 2]).T


@pytest.mark.parametrize("angle", [0.0, 0.6, 0.8487947921838759])
def test_block_inverse_of_the_sd_matrix_matches_lapack(angle):
    """The Schur-complement inverse (kept where its residual passes, else pivoted Gauss-Jordan) against
    numpy's LU inverse and 1-norm condition number, on moment matrices of neighbourhoods flattening
    towards a line at ``angle`` (kappa grows like scale^-4), within the forward error eps kappa."""
    rng = np.random.default_rng(11)
    for scale in (1.0, 0.1, 1e-2, 1e-3, 1e-5):
        u, v = rng.uniform(-0.7, 0.7, size=(2, 30))
        v *= scale
        cmat = _sd_moment_matrix_of(np.cos(angle) * u - np.sin(angle) * v, np.sin(angle) * u + np.cos(angle) * v)
        inverse = np.empty((5, 5))
        kappa = sd_inverse_2d(cmat.copy(), inverse)
        expected = np.linalg.cond(cmat, 1)
        if not expected < 1e14:
            assert kappa > 1e12  # numerically singular: far above any useful max_condition
            continue
        reference = np.linalg.inv(cmat)
        assert kappa == pytest.approx(expected, rel=1e-13 * expected)
        np.testing.assert_allclose(inverse, reference, rtol=0, atol=1e-13 * expected * np.abs(reference).max())


def test_a_nearly_collinear_neighbourhood_is_not_accepted_by_the_block_inverse():
    """Seven neighbours within 8e-5 r_e of a line at 0.85 rad: the Schur complement loses its accuracy
    (unchecked, the block inverse gives kappa 1.1e8 against numpy's 3.9e14, |CG - I| = 6e3), so the
    residual test hands the matrix to the pivoted inverse (inf here: a pivot below 1e-14 of the norm)."""
    angle, spread = 0.8487947921838759, 8.279495436613306e-05
    u = np.array([0.9148528474135686, -0.8006324253504487, 0.9863952758852852, 0.13459456789099833,
                  -0.2395003650920482, -0.17897720633283898, -0.35229680336101143])
    v = spread * np.array([-0.6672005240668766, -0.247854049721135, 0.7102542238566631, 0.13711610376193129,
                           -0.9738321676698274, 0.45081895952577655, 0.01808293529759664])
    cmat = _sd_moment_matrix_of(np.cos(angle) * u - np.sin(angle) * v, np.sin(angle) * u + np.cos(angle) * v)
    kappa = sd_inverse_2d(cmat.copy(), np.empty((5, 5)))
    assert kappa > 1e4 * DEFAULT_MAX_CONDITION and np.linalg.cond(cmat, 1) > 1e14


def test_block_inverse_hands_singular_blocks_to_the_pivoted_inverse():
    """A singular matrix (S = 0, or a determinant that underflows) gets inf; a singular gradient block A
    in a regular matrix gets the pivoted inverse and numpy's condition number."""
    rng = np.random.default_rng(12)
    a = np.array([[2.0, 0.3], [0.3, 1.0]])
    b, e = rng.standard_normal((2, 3)), rng.standard_normal((3, 2))
    singular_schur = np.block([[a, b], [e, e @ np.linalg.solve(a, b)]])  # D = E A^-1 B: S = 0
    for cmat in (singular_schur, np.diag([1.0, 1.0, 1e-103, 1e-103, 1e-103])):
        assert sd_inverse_2d(cmat, np.empty((5, 5))) == np.inf
    singular_gradient = np.block([[np.ones((2, 2)), b], [e, np.eye(3)]])
    inverse = np.empty((5, 5))
    kappa = sd_inverse_2d(singular_gradient.copy(), inverse)
    assert kappa == pytest.approx(np.linalg.cond(singular_gradient, 1), rel=1e-12)
    np.testing.assert_allclose(inverse, np.linalg.inv(singular_gradient), rtol=0, atol=1e-13 * kappa)


@pytest.mark.parametrize("method", ["ps", "sd"])
def test_assembly_is_bitwise_reproducible_whatever_the_heap_holds(method):
    """Loops that store never reassociate sums, so no run-time overlap check between buffers
    (which depends on where the allocator put them) can change the order of summation."""
    pts = perturbed_lattice(24, 0.4, 5, 2)
    box = Box.unit(2, True)
    first = build_operators(pts, 3.1 / 24, method=method, box=box)
    rng = np.random.default_rng(0)
    keep = []
    for _ in range(60):
        keep.append(np.empty(int(rng.integers(1, 4000))))
        again = build_operators(pts.copy(), 3.1 / 24, method=method, box=box)
        assert np.array_equal(again.laplacian.data, first.laplacian.data)
        assert np.array_equal(again.gradient[0].data, first.gradient[0].data)


def _cavity_laplacian(side=20):
    """SD Laplacian of a jittered side x side cloud plus one layer of wall particles (fluid rows first)."""
    fluid = np.clip(perturbed_lattice(side, 0.5, 3, 2), 0.4 / side, 1.0 - 0.4 / side)  # 0.02 at side 20
    t = (np.arange(side) + 0.5) / side
    walls = np.concatenate([np.c_[t, 0 * t], np.c_[t, 0 * t + 1], np.c_[0 * t, t], np.c_[0 * t + 1, t]])
    ops = build_operators(np.concatenate([fluid, walls]), 3.1 / side, method="sd", box=Box.unit(2, False),
                          gradient=False)
    return ops.laplacian, fluid.shape[0], walls.shape[0]


def _rows(lap):
    """``(starts, ends, indices, data)`` of the rows of a CSR matrix, as the diffusion kernels take them."""
    return lap.indptr[:-1], lap.indptr[1:], lap.indices, lap.data


def test_implicit_diffusion_matches_a_direct_solve():
    lap, nf, nw = _cavity_laplacian()
    rng = np.random.default_rng(1)
    values = rng.standard_normal((nf + nw, 2))
    a = 2e-4
    out = values[:nf].copy()
    iterations = implicit_diffusion(*_rows(lap), nf, values, a, 1e-12, 500, out)
    assert iterations > 0
    system = (sp.eye(nf) - a * lap[:nf, :nf]).tocsc()
    rhs = values[:nf] + a * (lap[:nf, nf:] @ values[nf:])
    exact = np.column_stack([spla.spsolve(system, rhs[:, k]) for k in range(2)])
    np.testing.assert_allclose(out, exact, rtol=0, atol=1e-10 * np.abs(exact).max())
    again = values[:nf].copy()
    implicit_diffusion(*_rows(lap), nf, values.copy(), a, 1e-12, 500, again)
    assert np.array_equal(again, out)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_implicit_diffusion_does_not_depend_on_the_thread_count():
    """From PARALLEL_ROWS rows the components run on their own threads, and the mat-vec rows always
    run in parallel, but every sum keeps its order, so one thread and two give the same bits, and so
    do the two paths (a cloud below and one above the threshold)."""
    threads = numba.get_num_threads()
    for side in (20, 70):
        lap, nf, nw = _cavity_laplacian(side)
        values = np.random.default_rng(7).standard_normal((nf + nw, 2))
        results = []
        try:
            for count in (1, 2):
                numba.set_num_threads(count)
                out = values[:nf].copy()
                a = 4.0 / side**2  # the diffusion number a / h^2 = 4 of the 20 x 20 cases
                assert implicit_diffusion(*_rows(lap), nf, values, a, 1e-10, 500, out) > 0
                results.append(out)
        finally:
            numba.set_num_threads(threads)
        assert (nf >= PARALLEL_ROWS) == (side == 70)
        assert np.array_equal(results[0], results[1])


def test_bicgstab_breakdown_returns_minus_one_at_once():
    """(I - L) with L = [[0, -1], [1, 2]]: Jacobi scaling diag(1, -1) makes r_hat . A M^-1 r = 0 in
    the first iteration for r = (1, 1); the solve reports failure and leaves the guess as it was."""
    indptr = np.array([0, 2, 4])
    indices = np.array([0, 1, 1, 0], dtype=np.int32)
    data = np.array([0.0, -1.0, 2.0, 1.0])
    values = np.array([[1.0, 0.0], [1.0, 0.0]])
    out = np.zeros((2, 2))
    assert implicit_diffusion(indptr[:-1], indptr[1:], indices, data, 2, values, 1.0, 1e-10, 500, out) == -1
    assert np.array_equal(out, np.zeros((2, 2)))


def test_lockstep_components_stop_on_their_own():
    """A component that is already solved stays put while the other iterates exactly as it would alone."""
    lap, nf, nw = _cavity_laplacian()
    values = np.zeros((nf + nw, 2))
    values[:, 0] = np.random.default_rng(5).standard_normal(nf + nw)
    out = values[:nf].copy()
    iterations = implicit_diffusion(*_rows(lap), nf, values, 0.01, 1e-10, 500, out)
    assert iterations > 0 and np.all(out[:, 1] == 0.0)
    both = values.copy()
    both[:, 1] = both[:, 0]
    twin = both[:nf].copy()
    implicit_diffusion(*_rows(lap), nf, both, 0.01, 1e-10, 500, twin)
    assert np.array_equal(twin[:, 0], out[:, 0]) and np.array_equal(twin[:, 1], out[:, 0])
    assert implicit_diffusion(*_rows(lap), nf, values, 0.01, 1e-14, 1, values[:nf].copy()) == -1


def test_explicit_diffusion_limit_is_the_gershgorin_bound_of_the_chosen_rows():
    lap, nf, _ = _cavity_laplacian()
    row_abs = np.asarray(abs(lap[:nf]).sum(axis=1)).ravel()
    # scipy sums each row in its own order, so the bound agrees to round-off, not bit for bit
    assert explicit_diffusion_limit(lap, 0.01, rows=nf) == pytest.approx(2.0 / (0.01 * float(row_abs.max())),
                                                                          rel=1e-14)
    assert explicit_diffusion_limit(lap[:nf], 0.01) == explicit_diffusion_limit(lap, 0.01, rows=nf)
    assert explicit_diffusion_limit(lap.tocoo(), 0.01) == explicit_diffusion_limit(lap, 0.01)
    with pytest.raises(InvalidArgumentError, match="rows = 0"):
        explicit_diffusion_limit(lap, 0.01, rows=0)
    with pytest.raises(InvalidArgumentError, match="scipy.sparse"):
        explicit_diffusion_limit(lap.toarray(), 0.01)


def test_interpolation_matches_all_pairs():
    rng = np.random.default_rng(2)
    positions = rng.random((900, 2))
    values = rng.standard_normal((900, 2))
    points = np.concatenate([rng.random((200, 2)), [[0.0, 0.0], [1.0, 0.5], [0.5, 1.0]]])
    r_e = 0.09
    got = interpolate_to_points(points, positions, values, r_e, (0.0, 0.0), (1.0, 1.0))
    dist = np.sqrt(((points[:, None, :] - positions[None, :, :]) ** 2).sum(axis=2))
    w = np.where(dist < r_e, r_e / np.maximum(dist, 1e-9 * r_e) - 1.0, 0.0)
    np.testing.assert_allclose(got, (w @ values) / w.sum(axis=1)[:, None], rtol=1e-12, atol=1e-14)


def test_close_pair_test_matches_all_pairs():
    rng = np.random.default_rng(3)
    positions = np.concatenate([rng.random((400, 2)), rng.random((40, 2)) * 0.01 + 0.5])
    h, d_min = 1.0 / 20, 0.4 / 20
    low, cell, ncx, ncy = cell_grid((0.0, 0.0), (1.0, 1.0), h)
    order, start = bin_particles(positions, low, cell, ncx, ncy)
    got = np.empty(positions.shape[0], dtype=bool)
    later_of_close_pairs(positions, d_min, low, cell, ncx, ncy, order, start, got)
    dist = np.sqrt(((positions[:, None, :] - positions[None, :, :]) ** 2).sum(axis=2))
    earlier = np.tril(np.ones_like(dist, dtype=bool), k=-1)  # [j, i]: i < j
    np.testing.assert_array_equal(got, (earlier & (dist < d_min)).any(axis=1))


def test_spatial_order_is_the_stable_sort_by_cell():
    rng = np.random.default_rng(4)
    pts = np.floor(rng.random((2000, 2)) * 40) / 40  # many particles on cell edges
    order = spatial_order(pts, 0.1, Box.unit(2, False))
    cells = np.minimum(np.floor(pts / 1.0 * 10).astype(int), 9)  # the kernel: floor((x - lower) / length * cells)
    np.testing.assert_array_equal(order, np.argsort(cells[:, 0] * 10 + cells[:, 1], kind="stable"))


def test_wrap_periodic_wraps_only_outside_coordinates_like_numpy_mod():
    pts = np.array([[-0.25, 0.5], [1.0, 3.75], [0.3, -1e-18], [2.5, 0.999999]])
    wrapped = wrap_periodic(pts, np.zeros(2), np.ones(2), np.array([True, False]))
    expected = pts.copy()
    expected[:, 0] = np.mod(pts[:, 0], 1.0)
    np.testing.assert_array_equal(wrapped, expected)
    assert wrapped[2, 1] == -1e-18  # bounded direction untouched
