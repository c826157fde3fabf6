"""Bad clouds and radii for the PS/SD operators (issue 17 item 5): memory estimated before allocating,
near-coincident particles refused for PS and SD alike, and the spacing rule judged on local
nearest-neighbour distances, so well-resolved clustered clouds pass."""

import numpy as np
import pytest

from partflow import validation
from partflow.arrangements import perturbed_lattice
from partflow.errors import DegenerateNeighbourhoodError, InvalidArgumentError
from partflow.operators import Box, build_operators, padded_laplacian
from partflow.operators.cloud_checks import MIN_SEPARATION


def _lattice(n: int) -> np.ndarray:
    g = (np.arange(n) + 0.5) / n
    return np.column_stack([np.repeat(g, n), np.tile(g, n)])


def test_an_oversized_r_e_is_refused_before_allocating(monkeypatch):
    monkeypatch.setattr(validation, "available_memory", lambda: 2_000_000_000)  # the limit: 1 GB
    pts = _lattice(100)  # 10^4 particles; r_e = 10 makes every pair a neighbour: 1e8 entries per matrix
    with pytest.raises(InvalidArgumentError, match=r"r_e = 10 needs about .* GB for 1e\+08 operator entries per "
                                                   r"matrix .*the limit is 1 GB"):
        build_operators(pts, 10.0, method="ps", box=Box.unit(2, False))
    with pytest.raises(InvalidArgumentError, match="r_e = 10 needs about"):
        padded_laplacian(pts, 10.0, method="sd", box=Box.unit(2, False), block_capacity=None)


def test_a_dense_cluster_is_refused_on_its_counted_entries(monkeypatch):
    monkeypatch.setattr(validation, "available_memory", lambda: 200_000_000)  # the limit: 100 MB
    # 3000 particles in a tiny patch of the unit box: the even-spread estimate is small, the count is not
    rng = np.random.default_rng(1)
    pts = 0.5 + 0.01 * rng.random((3000, 2))
    with pytest.raises(InvalidArgumentError, match=r"r_e = 0.05 needs about .* for 9e\+06 operator entries"):
        build_operators(pts, 0.05, method="ps", box=Box.unit(2, False))


@pytest.mark.parametrize("method", ["ps", "sd"])
def test_a_well_resolved_clustered_cloud_is_accepted(method):
    # 400 particles on a lattice of spacing 0.005 in a corner of the unit box: the mean spacing of the box
    # (0.05) is far above r_e = 3 local spacings, which the former box-area rule refused
    g = 0.4 + 0.005 * (np.arange(20) + 0.5)
    pts = np.column_stack([np.repeat(g, 20), np.tile(g, 20)])
    ops = build_operators(pts, 0.015, method=method, box=Box.unit(2, False))
    inner = np.all(np.abs(pts - 0.45) < 0.03, axis=1)
    lap = ops.apply_laplacian(pts[:, 0] ** 2 + pts[:, 1] ** 2)
    np.testing.assert_allclose(lap[inner], 4.0, rtol=1e-8 if method == "sd" else 0.05)


@pytest.mark.parametrize("method", ["ps", "sd"])
def test_near_coincident_particles_are_refused(method):
    pts = _lattice(16)
    pts[1] = pts[0] + [1e-7, 0.0]
    with pytest.raises(DegenerateNeighbourhoodError, match=r"particle 0 at .* is 1e-07 from particle 1 at .*below "
                                                           r"min_separation = 0.01 of the local spacing 0.06\d* ?: "
                                                           r"near-coincident") as info:
        build_operators(pts, 3.1 / 16, method=method, box=Box.unit(2, True))
    assert info.value.index == 0
    with pytest.raises(DegenerateNeighbourhoodError, match="near-coincident"):
        padded_laplacian(pts, 3.1 / 16, method=method, box=Box.unit(2, True), block_capacity=np.array([60_000]))
    # a caller that keeps its particles apart itself may skip the check (then PS runs, SD finds its
    # moment matrix singular)
    if method == "ps":
        padded_laplacian(pts, 3.1 / 16, method=method, box=Box.unit(2, True), block_capacity=None, min_separation=0.0)
    else:
        with pytest.raises(DegenerateNeighbourhoodError, match="singular or ill-conditioned"):
            padded_laplacian(pts, 3.1 / 16, method=method, box=Box.unit(2, True), block_capacity=None,
                             min_separation=0.0)
    with pytest.raises(InvalidArgumentError, match=r"min_separation = 1 is outside the allowed range \[0, 1\)"):
        build_operators(pts, 3.1 / 16, method=method, box=Box.unit(2, True), min_separation=1.0)


def test_separation_just_above_the_floor_is_accepted():
    pts = _lattice(16)
    pts[1] = pts[0] + [3 * MIN_SEPARATION / 16, 0.0]  # three times the floor (the local spacing is ~1/16)
    build_operators(pts, 3.1 / 16, method="sd", box=Box.unit(2, True))


def test_the_spacing_rule_names_the_particle_and_the_r_e_it_needs():
    pts = perturbed_lattice(8, 0.3, 0, 2)
    with pytest.raises(DegenerateNeighbourhoodError, match=r"r_e must exceed its distance to its second-nearest "
                                                           r"neighbour .*allowed range there \(0.1\d+, inf\)"):
        build_operators(pts, 0.1, method="sd", box=Box.unit(2, True))
    one_d = np.array([[0.1], [0.2], [0.3], [0.9]])
    with pytest.raises(DegenerateNeighbourhoodError, match=r"particle 3 at \(0.9,\) \(0 neighbours within r_e = 0.15"
                                                           r"\): r_e must exceed its distance to its nearest neighbour"
                                                           r" .*allowed range there \(0.6, inf\)"):
        build_operators(one_d, 0.15, method="ps", box=Box.unit(1, False))
