"""Weighted particle-to-point interpolation and the bilinear pressure gradient."""

import numpy as np
import pytest

from partflow.errors import InvalidArgumentError
from partflow.mppm.interpolation import ghost_padded_pressure, interpolate_to_points, pressure_gradient_at
from partflow.mppm.mesh import PressureMesh


def test_interpolation_reproduces_constants_and_lattice_linear_fields():
    g = (np.arange(40) + 0.5) / 40
    x, y = np.meshgrid(g, g, indexing="ij")
    positions = np.c_[x.ravel(), y.ravel()]
    values = np.c_[np.full(len(positions), 2.5), 1.0 + positions[:, 0] - 2 * positions[:, 1]]
    points = np.random.default_rng(0).uniform(0.3, 0.7, (50, 2))
    out = interpolate_to_points(points, positions, values, 3.1 / 40, (0, 0), (1, 1))
    assert np.allclose(out[:, 0], 2.5)
    # symmetric neighbourhoods: the weighted mean of a linear field is close to its value
    assert np.abs(out[:, 1] - (1 + points[:, 0] - 2 * points[:, 1])).max() < 0.02


def test_interpolation_of_a_particle_on_the_point_returns_its_value():
    positions = np.array([[0.5, 0.5], [0.52, 0.5], [0.5, 0.53]])
    out = interpolate_to_points(np.array([[0.5, 0.5]]), positions, np.array([7.0, 0.0, 0.0]), 0.1, (0, 0), (1, 1))
    assert out[0] == pytest.approx(7.0, rel=1e-6)


def test_interpolation_errors():
    positions = np.array([[0.1, 0.1], [0.2, 0.1]])
    with pytest.raises(InvalidArgumentError, match="no particle within re"):
        interpolate_to_points(np.array([[0.9, 0.9]]), positions, np.zeros(2), 0.1, (0, 0), (1, 1))
    with pytest.raises(InvalidArgumentError):
        interpolate_to_points(np.array([[0.1, 0.1]]), positions, np.zeros(3), 0.1, (0, 0), (1, 1))
    with pytest.raises(InvalidArgumentError):
        interpolate_to_points(np.array([[0.1, 0.1]]), positions, np.zeros(2), -1.0, (0, 0), (1, 1))


def test_bilinear_gradient_exact_for_bilinear_pressure_inside():
    mesh = PressureMesh(10, 10)
    x, y = np.meshgrid(mesh.x_centres(), mesh.y_centres(), indexing="ij")
    pressure = 1 + 2 * x - 3 * y + 4 * x * y
    points = np.random.default_rng(1).uniform(0.06, 0.94, (200, 2))
    grad = pressure_gradient_at(mesh, pressure, points)
    assert np.allclose(grad[:, 0], 2 + 4 * points[:, 1])
    assert np.allclose(grad[:, 1], -3 + 4 * points[:, 0])


def test_ghost_layer_mirrors_walls_and_fills_blocked_cells():
    blocked = np.zeros((6, 6), bool)
    blocked[:2, :2] = True
    mesh = PressureMesh(6, 6, blocked=blocked)
    pressure = np.arange(36.0).reshape(6, 6)
    padded = ghost_padded_pressure(mesh, pressure)
    assert np.all(padded[0, 1:-1][2:] == padded[1, 1:-1][2:])
    assert np.all(np.isfinite(padded))
    assert padded[2, 2] == pytest.approx(np.mean([pressure[2, 1], pressure[1, 2]]), rel=0.5)
