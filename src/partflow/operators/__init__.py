"""Particle operators: neighbour search, the kernel weight, PS and SD gradient and Laplacian."""

from partflow.operators.assembly import (
    DEFAULT_MAX_CONDITION,
    METHODS,
    ROWS_PER_BLOCK,
    PaddedLaplacian,
    ParticleOperators,
    build_operators,
    padded_laplacian,
    particle_smoothing_gradient,
    particle_smoothing_laplacian,
    smoothing_difference_gradient,
    smoothing_difference_laplacian,
)
from partflow.operators.box import Box
from partflow.operators.neighbours import neighbour_lists, spatial_order
from partflow.operators.weights import weight

__all__ = [
    "DEFAULT_MAX_CONDITION",
    "METHODS",
    "ROWS_PER_BLOCK",
    "Box",
    "PaddedLaplacian",
    "ParticleOperators",
    "build_operators",
    "neighbour_lists",
    "padded_laplacian",
    "particle_smoothing_gradient",
    "particle_smoothing_laplacian",
    "smoothing_difference_gradient",
    "smoothing_difference_laplacian",
    "spatial_order",
    "weight",
]
