"""Particle-to-mesh and mesh-to-particle transfers of MPPM.

* :func:`interpolate_to_points` - ``method="weighted"``: the seed's weighted interpolation (slide
  "Pressure equation") ``u_e* = sum_p u_p* w(r_pe, re) / sum_p w(r_pe, re)``, used for face
  velocities and for sampling profiles; ``method="quadratic"``: a weighted least-squares quadratic
  with the same weight and radius (exact for quadratic fields), used by default for the velocity
  of particles added into holes, where the weighted average's O(re^2) smoothing would act as an
  artificial viscosity each time a particle is replaced (see :class:`partflow.mppm.Settings`).
* :func:`face_velocities` - ``u_e*`` on x-faces, ``v_n*`` on y-faces; closed faces (box walls and
  faces of blocked cells) take the wall's velocity.
* :func:`pressure_gradient_at` - gradient of the bilinear shape function (slide "Pressure gradient")
  with a ghost layer that mirrors the pressure across walls (``dp/dn = 0``).
"""

from __future__ import annotations

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.mppm.impl.kernels import (
    bilinear_gradient,
    fill_blocked_cells,
    quadratic_interpolation,
    weighted_interpolation,
)
from partflow.mppm.mesh import PressureMesh
from partflow.operators.box import Box
from partflow.operators.neighbours import cell_list
from partflow.validation import check_choice, check_finite_array, check_real

INTERPOLATIONS = {"weighted": weighted_interpolation, "quadratic": quadratic_interpolation}


def cell_grid(lower: tuple[float, float], upper: tuple[float, float],
              size: float) -> tuple[np.ndarray, float, int, int]:
    """``(lower, cell, ncx, ncy)`` of a cell list over the box with square cells of side ``cell >= size``."""
    low = np.asarray(lower, dtype=float)
    lengths = np.asarray(upper, dtype=float) - low
    ncx, ncy = (max(1, int(length / size)) for length in lengths)
    return low, float(max(lengths[0] / ncx, lengths[1] / ncy)), ncx, ncy


def interpolate_to_points(points: np.ndarray, positions: np.ndarray, values: np.ndarray, re: float,
                          lower: tuple[float, float], upper: tuple[float, float],
                          method: str = "weighted") -> np.ndarray:
    """``values`` (``(n,)`` or ``(n, 2)``) of the particles within ``re`` interpolated to each point,
    by the seed's weighted average (``method="weighted"``) or the weighted least-squares quadratic
    (``"quadratic"``; where its moment matrix is singular, e.g. fewer than six particles in reach, the
    weighted average).

    Raises :class:`InvalidArgumentError` if a point has no particle within ``re``.
    """
    kernel = INTERPOLATIONS[check_choice("method", method, tuple(INTERPOLATIONS))]
    radius = check_real("re", re, low=0.0, low_open=True)
    pts = check_finite_array("points", points, ndim=2, shape=(None, 2))
    pos = check_finite_array("positions", positions, ndim=2, shape=(None, 2))
    vals = check_finite_array("values", values)
    column = vals.ndim == 1
    if vals.shape[0] != pos.shape[0] or vals.ndim > 2 or (vals.ndim == 2 and vals.shape[1] != 2):
        raise InvalidArgumentError(f"values has shape {vals.shape}, expected ({pos.shape[0]},) or ({pos.shape[0]}, 2)")
    vals2 = np.c_[vals, np.zeros_like(vals)] if column else vals
    cells = cell_list(pos, radius, Box(tuple(lower), tuple(upper), (False, False)))
    out = np.empty((pts.shape[0], 2))
    kernel(pts, vals2[cells.order], radius, cells, out)
    if np.isnan(out[:, 0]).any():
        bad = int(np.flatnonzero(np.isnan(out[:, 0]))[0])
        raise InvalidArgumentError(f"point {tuple(pts[bad])} has no particle within re = {radius:g}; "
                                   "the cloud has a hole larger than the influence radius")
    return out[:, 0] if column else out


def face_velocities(mesh: PressureMesh, positions: np.ndarray, velocities: np.ndarray, re: float,
                    closed_u: np.ndarray, closed_v: np.ndarray,
                    method: str = "weighted") -> tuple[np.ndarray, np.ndarray]:
    """``(u_face, v_face)`` from particle velocities (:func:`interpolate_to_points` by ``method``);
    closed faces keep ``closed_u``/``closed_v``.

    ``closed_u`` (``(nx+1, ny)``) and ``closed_v`` (``(nx, ny+1)``) hold the wall velocity normal to
    each closed face (their entries on open faces are ignored).
    """
    points, open_x, open_y = mesh.open_face_points
    values = interpolate_to_points(points, positions, velocities, re, mesh.lower, mesh.upper, method)
    count_x = int(open_x.sum())
    u_face = np.array(closed_u, dtype=float, copy=True)
    v_face = np.array(closed_v, dtype=float, copy=True)
    u_face[open_x] = values[:count_x, 0]
    v_face[open_y] = values[count_x:, 1]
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
