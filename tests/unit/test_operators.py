"""Unit tests of the PS and SD operators: weight, accuracy, conditioning and bad input."""

import numpy as np
import pytest

from partflow import DegenerateNeighbourhoodError, InvalidArgumentError
from partflow.arrangements import perturbed_lattice
from partflow.operators import (
    DEFAULT_MAX_CONDITION,
    Box,
    build_operators,
    neighbour_lists,
    particle_smoothing_laplacian,
    smoothing_difference_gradient,
    spatial_order,
    weight,
)


def test_weight_values():
    r = np.array([0.0, 0.25, 0.5, 1.0, 1.5])
    np.testing.assert_allclose(weight(r, 1.0), [0.0, 3.0, 1.0, 0.0, 0.0])
    with pytest.raises(InvalidArgumentError, match="r must be non-negative"):
        weight(np.array([-0.1]), 1.0)
    with pytest.raises(InvalidArgumentError, match="r_e = 0"):
        weight(np.array([0.1]), 0.0)


def _wave(pts):
    x = 2 * np.pi * pts[:, 0]
    y = 2 * np.pi * pts[:, 1]
    return np.sin(x) * np.sin(y), -2 * (2 * np.pi) ** 2 * np.sin(x) * np.sin(y)


def test_ps_second_order_on_uniform_lattice():
    errors = []
    for n in (16, 32):
        pts = perturbed_lattice(n, 0.0, 0, 2)
        phi, lap = _wave(pts)
        ops = build_operators(pts, 3.1 / n, method="ps", box=Box.unit(2, True))
        errors.append(np.abs(ops.apply_laplacian(phi) - lap).max())
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_sd_gradient_second_order_on_perturbed_lattice():
    errors = []
    for n in (32, 64):
        pts = perturbed_lattice(n, 0.4, 3, 2)
        phi, _ = _wave(pts)
        exact = 2 * np.pi * np.cos(2 * np.pi * pts[:, 0]) * np.sin(2 * np.pi * pts[:, 1])
        grad = build_operators(pts, 3.1 / n, method="sd", box=Box.unit(2, True)).apply_gradient(phi)
        errors.append(np.abs(grad[:, 0] - exact).max())
    assert 3.0 < errors[0] / errors[1] < 5.0


def test_ps_gradient_exact_for_linear_data_where_theory_says_so():
    """PS gradient of a linear field: exact on any 1-D cloud and on a uniform 2-D lattice."""
    rng = np.random.default_rng(8)
    x = np.sort(rng.random(60))
    ops = build_operators(x[:, None], 0.12, method="ps", box=Box.unit(1, False))
    np.testing.assert_allclose(ops.apply_gradient(3.0 * x - 1.0)[:, 0], 3.0, rtol=1e-12)
    pts = perturbed_lattice(16, 0.0, 0, 2)
    ops = build_operators(pts, 3.1 / 16, method="ps", box=Box.unit(2, True))
    phi = 2.0 * np.sin(2 * np.pi * pts[:, 0])  # periodic; checks the PS gradient value on a smooth field too
    exact = 4 * np.pi * np.cos(2 * np.pi * pts[:, 0])
    grad = ops.apply_gradient(phi)
    assert np.abs(grad[:, 0] - exact).max() < 0.05 * np.abs(exact).max()
    np.testing.assert_allclose(grad[:, 1], 0.0, atol=1e-9)
    bounded = perturbed_lattice(12, 0.0, 0, 2)
    inner = np.all((bounded > 0.3) & (bounded < 0.7), axis=1)
    ops = build_operators(bounded, 0.2, method="ps", box=Box.unit(2, False))
    grad = ops.apply_gradient(2.0 * bounded[:, 0] - 5.0 * bounded[:, 1])
    np.testing.assert_allclose(grad[inner], np.tile([2.0, -5.0], (inner.sum(), 1)), rtol=1e-12)


def test_tiny_radius_does_not_exhaust_memory():
    rng = np.random.default_rng(1)
    pts = rng.random((50, 2))
    indptr, indices = neighbour_lists(pts, 1e-300, Box.unit(2, False))
    assert indices.size == 0 and indptr.size == 51
    order = spatial_order(pts, 1e-20, Box.unit(2, False))
    assert sorted(order.tolist()) == list(range(50))


def test_condition_numbers_on_perturbed_lattices_are_small():
    worst = 0.0
    for alpha in (0.0, 0.5, 0.9):
        for factor in (2.1, 3.1, 4.1):
            pts = perturbed_lattice(20, alpha, 1, 2)
            ops = build_operators(pts, factor / 20, method="sd", box=Box.unit(2, True), gradient=False)
            worst = max(worst, float(ops.condition_number.max()))
    assert worst < 1e5 < DEFAULT_MAX_CONDITION


def test_too_few_neighbours_names_the_particle():
    pts = np.array([[0.1, 0.1], [0.12, 0.1], [0.11, 0.12], [0.9, 0.9], [0.1, 0.13], [0.13, 0.12]])
    with pytest.raises(DegenerateNeighbourhoodError) as info:
        build_operators(pts, 0.45, method="ps", box=Box.unit(2, False))
    assert info.value.index == 3
    assert info.value.position == (0.9, 0.9)
    assert info.value.neighbour_count == 0
    assert "particle 3 at (0.9, 0.9) (0 neighbours" in str(info.value)


def test_collinear_cloud_is_singular_for_sd():
    x = np.linspace(0.0, 1.0, 20)
    pts = np.column_stack([x, np.full_like(x, 0.5)])
    with pytest.raises(DegenerateNeighbourhoodError, match="singular or ill-conditioned") as info:
        build_operators(pts, 0.3, method="sd", box=Box.unit(2, False))
    assert info.value.neighbour_count >= 5
    assert info.value.condition_number is not None and not np.isfinite(info.value.condition_number) \
        or info.value.condition_number > DEFAULT_MAX_CONDITION


def test_sd_needs_five_neighbours_in_2d():
    rng = np.random.default_rng(0)
    pts = rng.random((4, 2)) * 0.1
    with pytest.raises(DegenerateNeighbourhoodError, match="SD in 2-D needs at least 5"):
        build_operators(pts, 0.9, method="sd", box=Box.unit(2, False))


def test_bad_arguments():
    pts = perturbed_lattice(8, 0.3, 0, 2)
    box = Box.unit(2, True)
    with pytest.raises(InvalidArgumentError, match="method = 'fd' is not one of"):
        build_operators(pts, 0.3, method="fd", box=box)
    with pytest.raises(DegenerateNeighbourhoodError, match=r"within r_e = 0.1\): r_e must exceed its distance to its "
                       r"second-nearest neighbour .*allowed range there \(0.1\d+, inf\)"):
        build_operators(pts, 0.1, method="ps", box=box)
    with pytest.raises(InvalidArgumentError, match="box must be a partflow.operators.Box"):
        build_operators(pts, 0.3, method="ps", box=(0, 1))
    ops = build_operators(pts, 0.3, method="sd", box=box)
    with pytest.raises(InvalidArgumentError, match=r"values has shape \(5,\), expected \(64,\)"):
        ops.apply_laplacian(np.zeros(5))
    with pytest.raises(InvalidArgumentError, match="values must be finite"):
        ops.apply_gradient(np.full(64, np.inf))
    with pytest.raises(InvalidArgumentError, match="positions holds 1 particle"):
        build_operators(np.array([[0.5, 0.5]]), 0.3, method="ps", box=box)
    with pytest.raises(InvalidArgumentError, match="laplacian must be True or False"):
        build_operators(pts, 0.3, method="ps", box=box, laplacian="yes")
    with pytest.raises(InvalidArgumentError, match="method = "):
        build_operators(pts, 0.3, method=np.array(["ps"]), box=box)
    for bad in (None, "abc", float("nan"), -0.3):
        with pytest.raises(InvalidArgumentError, match="r_e "):
            particle_smoothing_laplacian(pts, np.zeros(64), bad)


def test_box_arguments():
    with pytest.raises(InvalidArgumentError, match="box.periodic = True must be a tuple of booleans"):
        Box((0.0,), (1.0,), True)
    with pytest.raises(InvalidArgumentError, match="box.periodic"):
        Box((0.0, 0.0), (1.0, 1.0), ("no", "no"))
    with pytest.raises(InvalidArgumentError, match="periodic must be True or False"):
        Box.unit(2, periodic="x")
    with pytest.raises(InvalidArgumentError, match="dimension must be an integer"):
        Box.unit(1.0)
    with pytest.raises(InvalidArgumentError, match="margin = -1"):
        Box.enclosing(np.zeros((3, 2)), -1.0)


def test_convenience_functions_match_operators():
    rng = np.random.default_rng(4)
    pts = rng.random((300, 2))
    phi = pts[:, 0] ** 2 + 3 * pts[:, 1]
    box = Box.unit(2, False)
    ops = build_operators(pts, 0.2, method="ps", box=box)
    np.testing.assert_allclose(particle_smoothing_laplacian(pts, phi, 0.2, box), ops.apply_laplacian(phi))
    grad = smoothing_difference_gradient(pts, phi, 0.2, box)
    np.testing.assert_allclose(grad, np.column_stack([2 * pts[:, 0], np.full(300, 3.0)]), atol=1e-9)


def test_arrangement_arguments():
    with pytest.raises(InvalidArgumentError, match=r"n_cells = 1 is outside the allowed range \[2, inf\]"):
        perturbed_lattice(1, 0.3, 0, 1)
    with pytest.raises(InvalidArgumentError, match=r"alpha = 1 is outside the allowed range \[0, 1\)"):
        perturbed_lattice(8, 1.0, 0, 1)
    with pytest.raises(InvalidArgumentError, match="alpha = -0.1"):
        perturbed_lattice(8, -0.1, 0, 2)
    a = perturbed_lattice(8, 0.3, 5, 2)
    np.testing.assert_array_equal(a, perturbed_lattice(8, 0.3, 5, 2))
    assert a.shape == (64, 2)
