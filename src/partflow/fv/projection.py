"""The FV reference's own pressure projection on the staggered (MAC) mesh, written apart from MPPM's.

The projection step of the incompressible equations (Hwang's slide "Projection method"; Chorin 1968,
Harlow and Welch 1965), with ``rho = 1``:

    u^{n+1} = u* - dt G p,      D G p = (1/dt) D u*,

from sparse matrices assembled once per mesh:

* ``D`` (cells x faces), the cell divergence ``(D u)_P = (u_e - u_w)/dx + (v_n - v_s)/dy`` over every
  face (closed faces carry their prescribed velocity: walls, blocked cells, the inlet);
* ``G`` (active faces x cells), the face gradient on the *active* faces: ``(p_E - p_P)/dx`` and
  ``(p_N - p_P)/dy`` on the open faces (fluid on both sides), and, with ``outlet = True``, the
  pressure outlet ``p = 0`` on the faces ``x = upper[0]`` next to a fluid cell,
  ``(0 - p_P)/(dx/2)``. A closed face is not corrected: ``dp/dn = 0`` (homogeneous Neumann) there.

With ``D_a`` the columns of ``D`` of the active faces and ``W`` the diagonal of 1 on open faces and 2
on outlet faces, ``G = -W D_a^T`` and the pressure matrix is ``A = -D_a G = D_a W D_a^T``, the
cell-centred five-point Laplacian with its sign reversed (symmetric positive semi-definite):
``A p = -(1/dt) D u*``. On a fluid region without an outlet face ``A`` has the constant null
space. Its work is done once per mesh (``method``):

* ``"splu"`` (any mesh): the null space is deflated by removing the unknown and the equation of the
  first cell of each closed fluid region (its pressure is set to zero; the dropped equation holds by
  the compatibility ``sum_P (D u*)_P dx dy = 0`` of a closed region); the reduced matrix is positive
  definite, factorised once with SuperLU (symmetric mode, minimum-degree ordering on ``A^T + A``), and
  every solve reuses the factor (two triangular solves).
* ``"eigen"`` (no blocked cells): fast diagonalisation in y with tridiagonal solves in x
  (:class:`partflow.fv.poisson.SeparableRectangle`; the constant mode of a closed box deflated by
  ``x_0 = 0`` in its x-solve);
* ``"split"`` (blocked cells in the lower-left corner and the outlet, the backward-facing step): the
  inlet channel by sparse LU, the rectangle behind the step by fast diagonalisation, coupled through
  their interface (:class:`partflow.fv.poisson.CornerSplit`).

``"auto"`` takes ``"eigen"`` or ``"split"`` where they apply, else ``"splu"``. On a mesh without an
outlet the pressure is returned with zero mean over the fluid cells; with an outlet it is the pressure
relative to the outlet's. The costs of one projection by each method are benchmark
``test_fv_projection`` (``benchmarks/test_fv_benchmarks.py``).
"""

from __future__ import annotations

import numpy as np
import scipy.ndimage
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from partflow.errors import InvalidArgumentError
from partflow.fv.poisson import OUTLET_WEIGHT, CornerSplit, SeparableRectangle
from partflow.mesh import PressureMesh, corner_block
from partflow.validation import check_choice, check_finite_array, check_real

PROJECTION_METHODS = ("auto", "eigen", "split", "splu")


def divergence_matrix(mesh: PressureMesh) -> sp.csr_matrix:
    """``D`` of the module docstring, ``(nx ny) x ((nx+1) ny + nx (ny+1))``: cells in C order of the
    ``(nx, ny)`` array, then the x-faces ``(nx+1, ny)`` and the y-faces ``(nx, ny+1)`` in C order."""
    nx, ny = mesh.nx, mesh.ny
    cells = np.arange(nx * ny).reshape(nx, ny)
    x_faces = np.arange((nx + 1) * ny).reshape(nx + 1, ny)
    y_faces = (nx + 1) * ny + np.arange(nx * (ny + 1)).reshape(nx, ny + 1)
    rows = np.concatenate([cells.ravel()] * 4)
    cols = np.concatenate([x_faces[1:].ravel(), x_faces[:-1].ravel(), y_faces[:, 1:].ravel(), y_faces[:, :-1].ravel()])
    size = nx * ny
    vals = np.concatenate([np.full(size, 1.0 / mesh.dx), np.full(size, -1.0 / mesh.dx),
                           np.full(size, 1.0 / mesh.dy), np.full(size, -1.0 / mesh.dy)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(size, (nx + 1) * ny + nx * (ny + 1)))


class MACProjection:
    """The projection of the module docstring on ``mesh`` (``outlet``: the pressure outlet at ``x = upper[0]``;
    ``method``: "auto", "eigen", "split" or "splu"). ``matrix`` is the assembled ``A`` on the fluid cells (C
    order), ``active_x``/``active_y`` the masks of the faces that the projection corrects."""

    def __init__(self, mesh: PressureMesh, *, outlet: bool = False, method: str = "auto") -> None:
        if not isinstance(mesh, PressureMesh):
            raise InvalidArgumentError(f"mesh must be a PressureMesh, got {type(mesh).__name__}")
        method = check_choice("method", method, PROJECTION_METHODS)
        corner = corner_block(mesh.blocked)
        if method == "eigen" and mesh.blocked is not None:
            raise InvalidArgumentError("method = 'eigen' needs a mesh without blocked cells; use 'splu' or 'auto'")
        if method == "split" and (corner is None or not outlet):
            raise InvalidArgumentError("method = 'split' needs the blocked cells to fill one rectangle [:nu, :ns] in "
                                       "the lower-left corner and outlet = True; use 'splu' or 'auto'")
        if method == "auto":
            method = "eigen" if mesh.blocked is None else "split" if corner is not None and outlet else "splu"
        self.method = method
        self.mesh = mesh
        self.outlet = bool(outlet)
        fluid = mesh.fluid
        outlet_x = np.zeros((mesh.nx + 1, mesh.ny), dtype=bool)
        if self.outlet:
            outlet_x[-1] = fluid[-1]
            if not outlet_x.any():
                raise InvalidArgumentError("outlet = True needs a fluid cell next to the outlet x = upper[0]")
        self.active_x = mesh.open_x_faces() | outlet_x
        self.active_y = mesh.open_y_faces()
        active = np.concatenate([self.active_x.ravel(), self.active_y.ravel()])
        self._active = np.flatnonzero(active)
        weights = np.concatenate([np.where(outlet_x, OUTLET_WEIGHT, 1.0).ravel(), np.ones(self.active_y.size)])
        self._weights = weights[self._active]
        self._fluid = np.flatnonzero(fluid.ravel())
        full = divergence_matrix(mesh)
        self._divergence = full[self._fluid]
        d_active = self._divergence[:, self._active].tocsc()
        self.matrix = (d_active @ sp.diags(self._weights) @ d_active.T).tocsc()
        self._gradient_t = d_active.T.tocsr()  # -G = W D_a^T, W applied after the product
        if self.method == "eigen":
            self._direct = SeparableRectangle(mesh.nx, mesh.ny, mesh.dx, mesh.dy, self.outlet)
        elif self.method == "split":
            self._direct = CornerSplit(mesh.nx, mesh.ny, *corner, mesh.dx, mesh.dy)
        else:
            self._keep = self._deflated_unknowns(fluid, outlet_x)
            reduced = self.matrix[self._keep][:, self._keep].tocsc()
            self._lu = spla.splu(reduced, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                                 options={"SymmetricMode": True})

    def _deflated_unknowns(self, fluid: np.ndarray, outlet_x: np.ndarray) -> np.ndarray:
        """Positions (among the fluid cells) of the unknowns kept: all but the first cell of each
        connected fluid region (4-neighbours) that has no outlet face."""
        labels, count = scipy.ndimage.label(fluid)
        labels_fluid = labels.ravel()[self._fluid]
        with_outlet = set(np.unique(labels[-1][outlet_x[-1]]).tolist())
        keep = np.ones(self._fluid.size, dtype=bool)
        for region in range(1, count + 1):
            if region not in with_outlet:
                keep[int(np.flatnonzero(labels_fluid == region)[0])] = False
        return np.flatnonzero(keep)

    def divergence(self, u_face: np.ndarray, v_face: np.ndarray) -> np.ndarray:
        """``D u`` on the cells ``(nx, ny)`` (zero in blocked cells)."""
        mesh = self.mesh
        u = check_finite_array("u_face", u_face, shape=(mesh.nx + 1, mesh.ny))
        v = check_finite_array("v_face", v_face, shape=(mesh.nx, mesh.ny + 1))
        out = np.zeros(mesh.nx * mesh.ny)
        out[self._fluid] = self._divergence @ np.concatenate([u.ravel(), v.ravel()])
        return out.reshape(mesh.nx, mesh.ny)

    def solve_poisson(self, source: np.ndarray) -> np.ndarray:
        """``p`` on the cells with ``D G p = source`` on the fluid cells (the five-point Laplacian with the
        boundary conditions of the module docstring), zero in blocked cells; without an outlet the
        source must be compatible (zero sum over each fluid region) and ``p`` has zero mean."""
        mesh = self.mesh
        if self.method != "splu":
            pressure = self._direct.solve(-check_finite_array("source", source, shape=(mesh.nx, mesh.ny)))
            return pressure if self.outlet else pressure - pressure.mean()
        f = check_finite_array("source", source, shape=(mesh.nx, mesh.ny)).ravel()[self._fluid]
        solution = np.zeros(self._fluid.size)
        solution[self._keep] = self._lu.solve(-f[self._keep])
        if not self.outlet:
            solution -= solution.mean()
        pressure = np.zeros(mesh.nx * mesh.ny)
        pressure[self._fluid] = solution
        return pressure.reshape(mesh.nx, mesh.ny)

    def project(self, u_face: np.ndarray, v_face: np.ndarray,
                dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(p, u^{n+1}, v^{n+1})`` from ``u* = (u_face, v_face)``: ``D G p = D u*/dt``, ``u^{n+1} = u* - dt G p``."""
        dt = check_real("dt", dt, low=0.0, low_open=True)
        pressure = self.solve_poisson(self.divergence(u_face, v_face) / dt)
        faces = np.concatenate([np.asarray(u_face, dtype=float).ravel(), np.asarray(v_face, dtype=float).ravel()])
        faces[self._active] += dt * self._weights * (self._gradient_t @ pressure.ravel()[self._fluid])
        split = self.active_x.size
        return pressure, faces[:split].reshape(self.active_x.shape), faces[split:].reshape(self.active_y.shape)
