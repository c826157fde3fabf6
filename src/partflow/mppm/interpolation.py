"""Particle-to-mesh and mesh-to-particle transfers of MPPM.

* :func:`interpolate_to_points` - ``method="weighted"``: the seed's weighted interpolation (slide
  "Pressure equation") ``u_e* = sum_p u_p* w(r_pe, r_e) / sum_p w(r_pe, r_e)``, used for face
  velocities and for sampling profiles; ``method="quadratic"``: a weighted least-squares quadratic
  with the same weight and radius (exact for quadratic fields), used by default for the velocity
  of particles added into holes, where the weighted average's O(r_e^2) smoothing would act as an
  artificial viscosity each time a particle is replaced (see :class:`partflow.mppm.Settings`).
* :func:`face_velocities` - ``u_e*`` on x-faces, ``v_n*`` on y-faces; closed faces (box walls and
  faces of blocked cells) take the wall's velocity.
* :func:`pressure_gradient_at` - gradient of the bilinear shape function (Hwang's slide "Pressure gradient")
  with a ghost layer that mirrors the pressure across walls (``dp/dn = 0``).
"""

from __future__ import annotations

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.mesh import PressureMesh
from partflow.mppm.impl.kernels import (
    bilinear_gradient,
    fill_blocked_cells,
    quadratic_interpolation,
    weighted_interpolation,
)
from partflow.operators.box import Box
from partflow.operators.impl.neighbour_kernels import CellList
from partflow.operators.neighbours import cell_list
from partflow.validation import check_choice, check_finite_array, check_real


def _weighted_columns(points: np.ndarray, values: np.ndarray, r_e: float, cells: CellList,
                      out: np.ndarray) -> None:
    """Each column of ``values`` (``(n, k)``, sorted as ``cells``) by the seed's weighted average into
    ``out[:, k]`` (one kernel call per column)."""
    for k in range(values.shape[1]):
        weighted_interpolation(points, np.ascontiguousarray(values[:, k]), r_e, cells, out[:, k])


def _quadratic_columns(points: np.ndarray, values: np.ndarray, r_e: float, cells: CellList,
                       out: np.ndarray) -> None:
    """The weighted least-squares quadratic of ``values`` (``(n, 1)`` or ``(n, 2)``, sorted as ``cells``):
    the kernel fits two columns with one moment matrix (a single column is padded with zeros)."""
    if values.shape[1] == 2:
        quadratic_interpolation(points, values, r_e, cells, out)
        return
    both = np.empty((points.shape[0], 2))
    quadratic_interpolation(points, np.c_[values, np.zeros_like(values)], r_e, cells, both)
    out[:, 0] = both[:, 0]


INTERPOLATIONS = {"weighted": _weighted_columns, "quadratic": _quadratic_columns}


def cell_grid(lower: tuple[float, float], upper: tuple[float, float],
              size: float) -> tuple[np.ndarray, float, int, int]:
    """``(lower, cell, ncx, ncy)`` of a cell list over the box with square cells of side ``cell >= size``."""
    low = np.asarray(lower, dtype=float)
    lengths = np.asarray(upper, dtype=float) - low
    ncx, ncy = (max(1, int(length / size)) for length in lengths)
    return low, float(max(lengths[0] / ncx, lengths[1] / ncy)), ncx, ncy


def _checked_cloud(positions: np.ndarray, values: np.ndarray, r_e: float, lower: tuple[float, float],
                   upper: tuple[float, float], pairs: bool = False) -> tuple[CellList, np.ndarray]:
    """``(cell list of the particles, values as (n, k) in its sorted order)``; ``values`` of shape
    ``(n,)`` (k = 1, unless ``pairs``) or ``(n, 2)``."""
    pos = check_finite_array("positions", positions, ndim=2, shape=(None, 2))
    vals = check_finite_array("values", values)
    if vals.shape[0] != pos.shape[0] or vals.ndim > 2 or (vals.ndim == 2 and vals.shape[1] != 2) or (
            pairs and vals.ndim != 2):
        wanted = f"({pos.shape[0]}, 2)" if pairs else f"({pos.shape[0]},) or ({pos.shape[0]}, 2)"
        raise InvalidArgumentError(f"values has shape {vals.shape}, expected {wanted}")
    cells = cell_list(pos, r_e, Box(tuple(lower), tuple(upper), (False, False)))
    return cells, np.take(vals.reshape(vals.shape[0], -1), cells.order, axis=0)


def _check_covered(points: np.ndarray, out: np.ndarray, r_e: float) -> None:
    """A NaN in ``out`` (one value per point) marks a point without particles within ``r_e``."""
    missing = np.isnan(out)
    if missing.any():
        bad = int(np.flatnonzero(missing)[0])
        raise InvalidArgumentError(f"point {tuple(points[bad])} has no particle within r_e = {r_e:g}; "
                                   "the cloud has a hole larger than the influence radius")


def interpolate_to_points(points: np.ndarray, positions: np.ndarray, values: np.ndarray, r_e: float,
                          lower: tuple[float, float], upper: tuple[float, float],
                          method: str = "weighted") -> np.ndarray:
    """``values`` (``(n,)`` or ``(n, 2)``) of the particles within ``r_e`` interpolated to each point,
    by the seed's weighted average (``method="weighted"``) or the weighted least-squares quadratic
    (``"quadratic"``; where its moment matrix is singular, e.g. fewer than six particles in reach, the
    weighted average).

    Raises :class:`InvalidArgumentError` if a point has no particle within ``r_e``.
    """
    kernel = INTERPOLATIONS[check_choice("method", method, tuple(INTERPOLATIONS))]
    radius = check_real("r_e", r_e, low=0.0, low_open=True)
    pts = check_finite_array("points", points, ndim=2, shape=(None, 2))
    cells, sorted_values = _checked_cloud(positions, values, radius, lower, upper)
    out = np.empty((pts.shape[0], sorted_values.shape[1]))
    kernel(pts, sorted_values, radius, cells, out)
    _check_covered(pts, out[:, 0], radius)
    return out[:, 0] if np.ndim(values) == 1 else out


def face_velocities(mesh: PressureMesh, positions: np.ndarray, velocities: np.ndarray, r_e: float,
                    closed_u: np.ndarray, closed_v: np.ndarray,
                    method: str = "weighted") -> tuple[np.ndarray, np.ndarray]:
    """``(u_face, v_face)`` from particle velocities (:func:`interpolate_to_points` by ``method``:
    u at the open x-faces, v at the open y-faces); closed faces keep ``closed_u``/``closed_v``.

    ``closed_u`` (``(nx+1, ny)``) and ``closed_v`` (``(nx, ny+1)``) hold the wall velocity normal to
    each closed face (their entries on open faces are ignored).
    """
    kernel = INTERPOLATIONS[check_choice("method", method, tuple(INTERPOLATIONS))]
    radius = check_real("r_e", r_e, low=0.0, low_open=True)
    points, open_x, open_y = mesh.open_face_points
    count_x = int(open_x.sum())
    cells, sorted_values = _checked_cloud(positions, velocities, radius, mesh.lower, mesh.upper, pairs=True)
    normal = np.empty((points.shape[0], 1))
    for k, part in enumerate((slice(0, count_x), slice(count_x, None))):  # u at x-faces, v at y-faces
        kernel(points[part], sorted_values[:, k:k + 1], radius, cells, normal[part])
    normal = normal[:, 0]
    _check_covered(points, normal, radius)
    u_face = np.array(closed_u, dtype=float, copy=True)
    v_face = np.array(closed_v, dtype=float, copy=True)
    u_face[open_x] = normal[:count_x]
    v_face[open_y] = normal[count_x:]
    return u_face, v_face


def ghost_padded_pressure(mesh: PressureMesh, pressure: np.ndarray) -> np.ndarray:
    """Pressure with one ghost layer mirrored across the box walls; blocked cells take the mean
    of their fluid (or already filled) neighbours, layer by layer from the fluid inwards
    (:attr:`PressureMesh.blocked_fill_order`), so ``dp/dn ~ 0`` on every wall."""
    filled = np.array(pressure, dtype=float, order="C", copy=True)
    targets, sources = mesh.blocked_fill_order
    if targets.size:
        fill_blocked_cells(filled.reshape(-1), targets, sources)
    return np.pad(filled, 1, mode="edge")


def pressure_gradient_at(mesh: PressureMesh, pressure: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Bilinear shape-function gradient of the cell-centred ``pressure`` at ``points`` (``(m, 2)``)."""
    pts = check_finite_array("points", points, ndim=2, shape=(None, 2))
    out = np.empty_like(pts)
    bilinear_gradient(pts, ghost_padded_pressure(mesh, pressure), np.asarray(mesh.lower), mesh.dx, mesh.dy, out)
    return out
