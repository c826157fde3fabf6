"""Diagnostics on the staggered face field: centreline profiles, stream function, primary vortex
and recirculation flow rate (Hwang's slides "Lid-driven cavity": streamlines, "Recirculation flow rate",
"Horizontal/Vertical velocity"), and the particle density in a recirculation (Hwang's slides "Backward
facing step flow").

The face field is the divergence-free ``(u_face, v_face)`` of a :class:`PressureMesh`
(shapes ``(nx+1, ny)`` and ``(nx, ny+1)``); walls are at rest except the lid ``y = upper``
which moves with ``lid_velocity`` in +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from partflow.errors import InvalidArgumentError
from partflow.mesh import PressureMesh
from partflow.validation import check_finite_array, check_real


def _check_faces(mesh: PressureMesh, u_face: np.ndarray | None, v_face: np.ndarray | None = None) -> None:
    if u_face is not None:
        check_finite_array("u_face", u_face, shape=(mesh.nx + 1, mesh.ny))
    if v_face is not None:
        check_finite_array("v_face", v_face, shape=(mesh.nx, mesh.ny + 1))


def _extended_u(mesh: PressureMesh, u_face: np.ndarray, lid_velocity: float) -> RegularGridInterpolator:
    y = np.concatenate(([mesh.lower[1]], mesh.y_centres(), [mesh.upper[1]]))
    values = np.empty((mesh.nx + 1, mesh.ny + 2))
    values[:, 1:-1] = u_face
    values[:, 0] = 0.0
    values[:, -1] = lid_velocity
    return RegularGridInterpolator((mesh.x_faces(), y), values)


def _extended_v(mesh: PressureMesh, v_face: np.ndarray) -> RegularGridInterpolator:
    x = np.concatenate(([mesh.lower[0]], mesh.x_centres(), [mesh.upper[0]]))
    values = np.zeros((mesh.nx + 2, mesh.ny + 1))
    values[1:-1] = v_face
    return RegularGridInterpolator((x, mesh.y_faces()), values)


def face_velocity_at(mesh: PressureMesh, u_face: np.ndarray, v_face: np.ndarray, points: np.ndarray,
                     lid_velocity: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear interpolation of the staggered components at ``points`` (``(m, 2)``), walls included."""
    _check_faces(mesh, u_face, v_face)
    check_real("lid_velocity", lid_velocity)
    pts = check_finite_array("points", points, ndim=2, shape=(None, 2))
    pts = np.clip(pts, mesh.lower, mesh.upper)
    return _extended_u(mesh, u_face, lid_velocity)(pts), _extended_v(mesh, v_face)(pts)


def stream_function(mesh: PressureMesh, u_face: np.ndarray) -> np.ndarray:
    """``psi`` at the mesh nodes ``(nx+1, ny+1)``: ``psi(x, y) = int_0^y u dy``, ``psi = 0`` on the walls.

    ``u = d psi/dy``, so the clockwise primary vortex of a lid moving in +x has ``psi < 0``.
    """
    _check_faces(mesh, u_face)
    psi = np.zeros((mesh.nx + 1, mesh.ny + 1))
    psi[:, 1:] = np.cumsum(u_face * mesh.dy, axis=1)
    return psi


@dataclass(frozen=True)
class Vortex:
    """Extremum of the stream function: value and centre (sub-cell by a quadratic fit)."""

    psi: float
    x: float
    y: float


def primary_vortex(mesh: PressureMesh, psi: np.ndarray) -> Vortex:
    """Minimum of ``psi`` over the interior nodes, centre refined by a 1-D parabola in x and y."""
    check_finite_array("psi", psi, shape=(mesh.nx + 1, mesh.ny + 1))
    interior = psi[1:-1, 1:-1]
    i, j = np.unravel_index(int(np.argmin(interior)), interior.shape)
    i += 1
    j += 1

    def offset(minus: float, centre: float, plus: float) -> float:
        curvature = minus - 2.0 * centre + plus
        return 0.0 if curvature <= 0.0 else float(np.clip(0.5 * (minus - plus) / curvature, -0.5, 0.5))

    sx = offset(psi[i - 1, j], psi[i, j], psi[i + 1, j])
    sy = offset(psi[i, j - 1], psi[i, j], psi[i, j + 1])
    ax = psi[i - 1, j] - 2 * psi[i, j] + psi[i + 1, j]
    ay = psi[i, j - 1] - 2 * psi[i, j] + psi[i, j + 1]
    value = psi[i, j] - 0.25 * (ax * sx * sx + ay * sy * sy) if ax > 0 and ay > 0 else psi[i, j]
    return Vortex(psi=float(value), x=float(mesh.x_faces()[i] + sx * mesh.dx),
                  y=float(mesh.y_faces()[j] + sy * mesh.dy))


def recirculation_flow_rate(mesh: PressureMesh, u_face: np.ndarray, x: float | None = None) -> float:
    """Return flow through the vertical line ``x`` (default the centre): ``Q = int max(-u, 0) dy``.

    This is the volume flux per unit depth carried back against the lid by the primary vortex;
    at steady state it equals ``-psi_min`` on that line.
    """
    _check_faces(mesh, u_face)
    xc = 0.5 * (mesh.lower[0] + mesh.upper[0]) if x is None else check_real(
        "x", x, low=mesh.lower[0], high=mesh.upper[0])
    s = (xc - mesh.lower[0]) / mesh.dx
    i = min(int(np.floor(s)), mesh.nx - 1)
    w = s - i
    column = (1.0 - w) * u_face[i] + w * u_face[i + 1]
    return float(np.sum(np.maximum(-column, 0.0)) * mesh.dy)


def profile_deviation(computed: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    """``(max, rms)`` of ``|computed - reference|`` over the points given."""
    got = check_finite_array("computed", computed, ndim=1)
    want = check_finite_array("reference", reference, shape=(got.size,))
    if got.size == 0:
        raise InvalidArgumentError("computed is empty; at least one point is needed")
    diff = np.abs(got - want)
    return float(diff.max()), float(np.sqrt(np.mean(diff * diff)))


def cell_counts(mesh: PressureMesh, positions: np.ndarray) -> np.ndarray:
    """Particles per pressure cell, ``(nx, ny)`` (a particle on the upper edge counts to the last cell)."""
    pts = check_finite_array("positions", positions, ndim=2, shape=(None, 2))
    i = np.clip(np.floor((pts[:, 0] - mesh.lower[0]) / mesh.dx).astype(np.int64), 0, mesh.nx - 1)
    j = np.clip(np.floor((pts[:, 1] - mesh.lower[1]) / mesh.dy).astype(np.int64), 0, mesh.ny - 1)
    counts = np.zeros((mesh.nx, mesh.ny))
    np.add.at(counts, (i, j), 1.0)
    return counts


def reversed_flow_cells(mesh: PressureMesh, u_face: np.ndarray, x_min: float = 0.0) -> np.ndarray:
    """``(nx, ny)`` bool: fluid cells right of ``x_min`` whose centre lies under the dividing streamline
    ``psi = 0`` of the lower wall (:func:`stream_function`, ``psi`` at the centre the mean of its four
    nodes): the fluid that recirculates behind a step, below the flow that passes over it."""
    psi = stream_function(mesh, u_face)
    centre = 0.25 * (psi[1:, 1:] + psi[:-1, 1:] + psi[1:, :-1] + psi[:-1, :-1])
    return (centre < 0.0) & (mesh.x_centres()[:, None] > x_min) & mesh.fluid


@dataclass(frozen=True)
class RegionDensity:
    """Mean particles per cell in a region against the whole fluid: ``ratio`` of the two means and
    ``half_width``, three standard errors of that ratio for ``cells`` independent cells with the
    whole fluid's per-cell spread (the band a uniform density stays in)."""

    cells: int
    region_mean: float
    fluid_mean: float
    ratio: float
    half_width: float


def region_density(mesh: PressureMesh, positions: np.ndarray, region: np.ndarray) -> RegionDensity:
    """:class:`RegionDensity` of the particles at ``positions`` in the cells ``region`` (``(nx, ny)`` bool)."""
    if region.shape != (mesh.nx, mesh.ny):
        raise InvalidArgumentError(f"region has shape {region.shape}, expected {(mesh.nx, mesh.ny)}")
    counts = cell_counts(mesh, positions)
    fluid = counts[mesh.fluid]
    cells = int(region.sum())
    if cells == 0:
        return RegionDensity(0, np.nan, float(fluid.mean()), np.nan, np.nan)
    region_mean = float(counts[region].mean())
    return RegionDensity(cells, region_mean, float(fluid.mean()), region_mean / float(fluid.mean()),
                         3.0 * float(fluid.std()) / np.sqrt(cells) / float(fluid.mean()))
