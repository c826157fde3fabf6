"""Unit tests of the PS and SD operators: weight, accuracy, conditioning and bad input."""

import numpy as np
import pytest

from partflow import DegenerateNeighbourhoodError, InvalidArgumentError
from partflow.arrangements import perturbed_lattice
from partflow.operators import (
    DEFAULT_MAX_CONDITION,
    Box,
    build_operators,
    particle_smoothing_laplacian,
    smoothing_difference_gradient,
    weight,
)


def test_weight_values():
    r = np.array([0.0, 0.25, 0.5, 1.0, 1.5])
    np.testing.assert_allclose(weight(r, 1.0), [0.0, 3.0, 1.0, 0.0, 0.0])
    with pytest.raises(InvalidArgumentError, match="r must be non-negative"):
        weight(np.array([-0.1]), 1.0)
    with pytest.raises(InvalidArgumentError, match="re = 0"):
        weight(np.array([0.1]), 0.0)


def _wave(pts):
    x = 2 * np.pi * pts[:, 0]
    y = 2 * np.pi * pts[:, 1]
    return np.sin(x) * np.sin(y), -2 * (2 * np.pi) ** 2 * np.sin(x) * np.sin(y)


@pytest.mark.parametrize("method", ["ps", "sd"])
def test_second_order_on_uniform_lattice(method):
    errors = []
    for n in (16, 32):
        pts = perturbed_lattice(n, 0.0, 0, 2)
        phi, lap = _wave(pts)
        ops = build_operators(pts, 3.1 / n, method=method, box=Box.unit(2, True))
        errors.append(np.abs(ops.apply_laplacian(phi) - lap).max())
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_rows_of_laplacian_and_gradient_sum_to_zero():
    pts = perturbed_lattice(12, 0.4, 2, 2)
    for method in ("ps", "sd"):
        ops = build_operators(pts, 3.1 / 12, method=method, box=Box.unit(2, True))
        for matrix in (ops.laplacian, *ops.gradient):
            np.testing.assert_allclose(matrix @ np.ones(pts.shape[0]), 0.0, atol=1e-9 * abs(matrix).max())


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
    with pytest.raises(InvalidArgumentError, match=r"re = 0.1 is not larger than the mean particle spacing 0.125"):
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
