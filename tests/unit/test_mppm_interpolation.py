"""Weighted particle-to-point interpolation and the bilinear pressure gradient."""

import numpy as np
import pytest

from partflow.errors import InvalidArgumentError
from partflow.mesh import PressureMesh
from partflow.mppm.impl.kernels import _constant_term
from partflow.mppm.interpolation import (
    face_velocities,
    ghost_padded_pressure,
    interpolate_to_points,
    pressure_gradient_at,
)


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
    with pytest.raises(InvalidArgumentError, match="no particle within r_e"):
        interpolate_to_points(np.array([[0.9, 0.9]]), positions, np.zeros(2), 0.1, (0, 0), (1, 1))
    with pytest.raises(InvalidArgumentError):
        interpolate_to_points(np.array([[0.1, 0.1]]), positions, np.zeros(3), 0.1, (0, 0), (1, 1))
    with pytest.raises(InvalidArgumentError):
        interpolate_to_points(np.array([[0.1, 0.1]]), positions, np.zeros(2), -1.0, (0, 0), (1, 1))


@pytest.mark.parametrize("method", ["weighted", "quadratic"])
def test_face_velocities_take_the_normal_component_at_each_open_face(method):
    """u on the open x-faces and v on the open y-faces, each as interpolate_to_points gives it (the
    weighted average also against the all-pairs sum); closed faces keep the wall velocity."""
    blocked = np.zeros((8, 8), bool)
    blocked[:3, :2] = True
    mesh = PressureMesh(8, 8, blocked=blocked)
    rng = np.random.default_rng(3)
    positions = rng.random((700, 2))
    velocities = rng.standard_normal((700, 2))
    closed_u = np.full((9, 8), 0.25)
    closed_v = np.full((8, 9), -0.5)
    r_e = 0.1
    u_face, v_face = face_velocities(mesh, positions, velocities, r_e, closed_u, closed_v, method)
    points, open_x, open_y = mesh.open_face_points
    expected = interpolate_to_points(points, positions, velocities, r_e, (0, 0), (1, 1), method)
    count_x = int(open_x.sum())
    assert np.array_equal(u_face[open_x], expected[:count_x, 0])
    assert np.array_equal(v_face[open_y], expected[count_x:, 1])
    assert np.all(u_face[~open_x] == 0.25) and np.all(v_face[~open_y] == -0.5)
    if method == "weighted":
        dist = np.sqrt(((points[:, None, :] - positions[None, :, :]) ** 2).sum(axis=2))
        w = np.where(dist < r_e, r_e / np.maximum(dist, 1e-9 * r_e) - 1.0, 0.0)
        reference = (w @ velocities) / w.sum(axis=1)[:, None]
        np.testing.assert_allclose(u_face[open_x], reference[:count_x, 0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(v_face[open_y], reference[count_x:, 1], rtol=1e-12, atol=1e-14)


def test_face_velocities_refuse_a_hole_larger_than_re():
    mesh = PressureMesh(4, 4)
    positions = np.array([[0.1, 0.1], [0.2, 0.1], [0.1, 0.2]])
    with pytest.raises(InvalidArgumentError, match="no particle within r_e"):
        face_velocities(mesh, positions, np.zeros((3, 2)), 0.2, np.zeros((5, 4)), np.zeros((4, 5)))
    with pytest.raises(InvalidArgumentError, match=r"values has shape \(3,\), expected \(3, 2\)"):
        face_velocities(mesh, positions, np.zeros(3), 0.9, np.zeros((5, 4)), np.zeros((4, 5)))


def test_one_component_values_equal_the_first_of_two():
    rng = np.random.default_rng(8)
    positions, points = rng.random((400, 2)), rng.uniform(0.1, 0.9, (30, 2))
    values = rng.standard_normal(400)
    for method in ("weighted", "quadratic"):
        single = interpolate_to_points(points, positions, values, 0.15, (0, 0), (1, 1), method)
        pair = interpolate_to_points(points, positions, np.c_[values, 2 * values], 0.15, (0, 0), (1, 1), method)
        assert single.shape == (30,) and np.array_equal(single, pair[:, 0])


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


def _quadratic(points):
    x, y = points[:, 0], points[:, 1]
    return np.c_[1 + 2 * x - y + 3 * x * x - x * y + 0.5 * y * y, -2 + x * x - 4 * y * y]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_quadratic_interpolation_is_exact_for_quadratics_on_a_random_cloud(seed):
    rng = np.random.default_rng(seed)
    positions = rng.random((3000, 2))
    points = rng.uniform(0.05, 0.95, (300, 2))
    out = interpolate_to_points(points, positions, _quadratic(positions), 0.06, (0, 0), (1, 1), method="quadratic")
    assert np.abs(out - _quadratic(points)).max() < 1e-10
    weighted = interpolate_to_points(points, positions, _quadratic(positions), 0.06, (0, 0), (1, 1))
    assert np.abs(weighted - _quadratic(points)).max() > 1e-3  # the seed's average smooths


def test_quadratic_interpolation_is_exact_next_to_a_one_sided_wall_row():
    # lattice at half spacings off the wall y = 0 plus a wall row at y = 0: the neighbourhood of a
    # point half a spacing above the wall is one-sided, where the weighted average is biased
    h = 1 / 17
    xs = (np.arange(-10, 10) + 0.5) * h
    ys = (np.arange(17) + 0.5) * h
    fluid = np.array([(x, y) for x in xs for y in ys])
    wall = np.c_[np.arange(-10, 10) * h, np.zeros(20)]
    positions = np.r_[fluid, wall]
    u = 6 * positions[:, 1] * (1 - positions[:, 1])
    point = np.array([[0.0, 0.5 * h]])
    exact = 6 * 0.5 * h * (1 - 0.5 * h)
    quadratic = interpolate_to_points(point, positions, u, 3.1 * h, (-1, 0), (1, 1), method="quadratic")
    weighted = interpolate_to_points(point, positions, u, 3.1 * h, (-1, 0), (1, 1))
    assert quadratic[0] == pytest.approx(exact, rel=1e-10)
    assert weighted[0] > 1.1 * exact


def test_quadratic_interpolation_falls_back_to_the_weighted_average_with_too_few_neighbours():
    positions = np.array([[0.5, 0.5], [0.55, 0.5], [0.5, 0.56], [0.45, 0.52]])
    values = np.array([1.0, 2.0, 3.0, 4.0])
    point = np.array([[0.51, 0.51]])
    args = (point, positions, values, 0.1, (0, 0), (1, 1))
    assert interpolate_to_points(*args, method="quadratic")[0] == pytest.approx(interpolate_to_points(*args)[0])


def test_interpolation_method_is_checked():
    positions = np.array([[0.1, 0.1], [0.2, 0.1]])
    with pytest.raises(InvalidArgumentError, match="method = 'cubic' is not one of"):
        interpolate_to_points(np.array([[0.1, 0.1]]), positions, np.zeros(2), 0.1, (0, 0), (1, 1), method="cubic")


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_elimination_with_row_swaps_matches_numpy(seed):
    # a non-symmetric matrix with a small leading pivot forces row swaps in every column
    rng = np.random.default_rng(seed)
    matrix = rng.normal(size=(6, 6))
    matrix[0, 0] = 1e-3
    rhs = rng.normal(size=(6, 2))
    expected = np.linalg.solve(matrix, rhs)[0]
    c0, c1, ok = _constant_term(matrix.copy(), rhs.copy())
    assert ok and np.allclose([c0, c1], expected, rtol=1e-10, atol=1e-12)
    singular = matrix.copy()
    singular[5] = singular[4]
    assert not _constant_term(singular, rhs.copy())[2]


def test_quadratic_interpolation_with_a_particle_on_the_point_returns_its_value():
    rng = np.random.default_rng(4)
    positions = np.r_[[[0.5, 0.5]], rng.uniform(0.4, 0.6, (40, 2))]
    values = rng.normal(size=41)
    out = interpolate_to_points(np.array([[0.5, 0.5]]), positions, values, 0.1, (0, 0), (1, 1), method="quadratic")
    assert out[0] == pytest.approx(values[0], abs=1e-6)


def _layered_fill_reference(mesh, pressure):
    """The definition, array by array: each sweep fills the blocked cells next to known ones with
    the mean of their known neighbours."""
    filled = np.array(pressure, dtype=float)
    known = mesh.fluid.copy()
    while not known.all():
        total = np.zeros_like(filled)
        count = np.zeros_like(filled)
        for axis in (0, 1):
            for shift in (1, -1):
                value = np.roll(np.where(known, filled, 0.0), shift, axis=axis)
                present = np.roll(known, shift, axis=axis).astype(float)
                edge = [slice(None)] * 2
                edge[axis] = 0 if shift == 1 else -1
                value[tuple(edge)] = 0.0
                present[tuple(edge)] = 0.0
                total += value
                count += present
        new = ~known & (count > 0)
        filled[new] = total[new] / count[new]
        known |= new
    return np.pad(filled, 1, mode="edge")


@pytest.mark.parametrize("shape", ["step", "l_shape", "islands", "none"])
def test_ghost_padded_pressure_fills_blocked_cells_layer_by_layer(shape):
    rng = np.random.default_rng(3)
    blocked = np.zeros((12, 9), dtype=bool)
    if shape == "step":
        blocked[:5, :4] = True
    elif shape == "l_shape":
        blocked[:6, :7] = True
        blocked[:3, 7:] = True
    elif shape == "islands":
        blocked = rng.random((12, 9)) < 0.4
        blocked[6, 4] = False
    mesh = PressureMesh(12, 9, (-1.0, 0.0), (3.0, 1.5), blocked=blocked)
    pressure = np.asfortranarray(rng.normal(size=(12, 9)))
    padded = ghost_padded_pressure(mesh, pressure)
    assert np.array_equal(padded, _layered_fill_reference(mesh, pressure))
    assert np.array_equal(padded[1:-1, 1:-1][mesh.fluid], pressure[mesh.fluid])
