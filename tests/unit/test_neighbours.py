"""Neighbour search against scipy.spatial.cKDTree, and spatial ordering."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from partflow import InvalidArgumentError
from partflow.operators import Box, neighbour_lists, spatial_order


def _as_sets(indptr, indices):
    return [set(indices[indptr[i]:indptr[i + 1]].tolist()) for i in range(indptr.size - 1)]


@pytest.mark.parametrize("dimension", [1, 2])
@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("r_e", [0.02, 0.11, 0.3, 0.49])
def test_matches_kdtree_on_random_cloud(dimension, periodic, r_e):
    rng = np.random.default_rng(7)
    n = 400 if dimension == 2 else 120
    pts = rng.random((n, dimension))
    box = Box.unit(dimension, periodic)
    indptr, indices = neighbour_lists(pts, r_e, box)
    tree = cKDTree(pts, boxsize=1.0 if periodic else None)
    expected = [set(p) - {i} for i, p in enumerate(tree.query_ball_point(pts, r_e))]
    assert _as_sets(indptr, indices) == expected


def test_rectangular_periodic_box_with_few_cells():
    rng = np.random.default_rng(3)
    pts = rng.random((300, 2)) * [2.0, 0.5] + [-1.0, 3.0]
    box = Box((-1.0, 3.0), (1.0, 3.5), (True, True))
    indptr, indices = neighbour_lists(pts, 0.2, box)
    shifted = pts - [-1.0, 3.0]
    tree = cKDTree(shifted, boxsize=[2.0, 0.5])
    expected = [set(p) - {i} for i, p in enumerate(tree.query_ball_point(shifted, 0.2))]
    assert _as_sets(indptr, indices) == expected


def test_no_self_and_symmetric():
    rng = np.random.default_rng(11)
    pts = rng.random((500, 2))
    indptr, indices = neighbour_lists(pts, 0.08, Box.unit(2, False))
    sets = _as_sets(indptr, indices)
    for i, s in enumerate(sets):
        assert i not in s
        for j in s:
            assert i in sets[j]


def test_spatial_order_groups_cells():
    rng = np.random.default_rng(5)
    pts = rng.random((1000, 2))
    box = Box.unit(2, False)
    order = spatial_order(pts, 0.1, box)
    assert sorted(order.tolist()) == list(range(1000))
    cells = np.floor(pts[order] / 0.1).astype(int)
    key = cells[:, 0] * 10 + cells[:, 1]
    assert np.all(np.diff(key) >= 0)


def test_bad_input():
    box = Box.unit(2, True)
    with pytest.raises(InvalidArgumentError, match="r_e = 0.6 must be below half the period"):
        neighbour_lists(np.zeros((3, 2)) + 0.5, 0.6, box)
    with pytest.raises(InvalidArgumentError, match="positions has 1 column"):
        neighbour_lists(np.zeros((3, 1)), 0.1, box)
    with pytest.raises(InvalidArgumentError, match="must be finite"):
        neighbour_lists(np.array([[0.1, np.nan], [0.2, 0.2]]), 0.1, box)
    with pytest.raises(InvalidArgumentError, match="outside the bounded box"):
        neighbour_lists(np.array([[0.1, 1.5], [0.2, 0.2]]), 0.1, Box.unit(2, False))
    with pytest.raises(InvalidArgumentError, match="r_e = -1"):
        neighbour_lists(np.zeros((3, 2)), -1.0, box)
    with pytest.raises(InvalidArgumentError, match="box.upper"):
        Box((0.0, 0.0), (1.0, 0.0), (False, False))
