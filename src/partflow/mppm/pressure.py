"""The five-point pressure equation of MPPM, factorised once per mesh.

Seed slide "Pressure equation" (with the coefficients of E/W and N/S as the derivation from
slide "Pressure mesh" gives them; the slide prints ``dy/dx`` on ``p_N`` and ``dx/dy`` on ``p_W``,
a typo):

    sum_f a_f (p_nb - p_P) = (rho/dt) [(u_e* - u_w*) dy + (v_n* - v_s*) dx],
    a_E = a_W = dy/dx,  a_N = a_S = dx/dy,

summed over the *open* faces of cell P only (a wall face keeps the wall's velocity, so it gets no
pressure correction: the homogeneous Neumann condition). The face correction

    u_e^{n+1} = u_e* - (dt/rho) (p_E - p_P)/dx,   v_n^{n+1} = v_n* - (dt/rho) (p_N - p_P)/dy

then makes every cell's net outflow vanish. The matrix has constant coefficients, so it is
diagonalised once by a type-II DCT (no blocked cells) or factorised once with ``splu``
(any blocked-cell mask); each step costs one transform pair or one pair of triangular solves.
The factorisation orders the columns by minimum degree on A^T + A (the matrix is symmetric but
for its pinned first row): on the n_h = 34 step mesh (748 x 66 cells) L and U hold 2.0 M entries
against 3.2 M with SuperLU's default COLAMD, and the solve, which streams them from memory every
step, takes about half the time.
The pressure is defined up to a constant; it is returned with zero mean over fluid cells.
"""

from __future__ import annotations

import numpy as np
import scipy.fft
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from partflow.errors import InvalidArgumentError
from partflow.mppm.impl.kernels import corrected_face_velocities
from partflow.mppm.mesh import PressureMesh
from partflow.validation import check_choice, check_finite_array, check_real

PRESSURE_METHODS = ("auto", "dct", "splu")


class PressureSolver:
    """Solve the seed's pressure equation on ``mesh`` (``method``: "auto", "dct" or "splu")."""

    def __init__(self, mesh: PressureMesh, method: str = "auto") -> None:
        check_choice("method", method, PRESSURE_METHODS)
        if method == "dct" and mesh.blocked is not None:
            raise InvalidArgumentError("method = 'dct' needs a mesh without blocked cells; use 'splu' or 'auto'")
        self.mesh = mesh
        self.method = ("dct" if mesh.blocked is None else "splu") if method == "auto" else method
        self._a_x = mesh.dy / mesh.dx
        self._a_y = mesh.dx / mesh.dy
        self._fluid = mesh.fluid
        if self.method == "dct":
            kx = np.arange(mesh.nx)
            ky = np.arange(mesh.ny)
            lam_x = -4.0 * np.sin(np.pi * kx / (2 * mesh.nx)) ** 2
            lam_y = -4.0 * np.sin(np.pi * ky / (2 * mesh.ny)) ** 2
            eig = self._a_x * lam_x[:, None] + self._a_y * lam_y[None, :]
            eig[0, 0] = 1.0  # the constant mode is set to zero in solve()
            self._inverse_eigenvalues = 1.0 / eig
            self._inverse_eigenvalues[0, 0] = 0.0
        else:
            self._index = -np.ones((mesh.nx, mesh.ny), dtype=np.int64)
            self._index[self._fluid] = np.arange(int(self._fluid.sum()))
            self._lu = spla.splu(self._assemble().tocsc(), permc_spec="MMD_AT_PLUS_A")

    def _assemble(self) -> sp.csr_matrix:
        """Sparse matrix of ``sum_f a_f (p_nb - p_P)`` over fluid cells, first row pinned."""
        mesh, index = self.mesh, self._index
        rows, cols, vals = [], [], []
        open_x, open_y = mesh.open_x_faces(), mesh.open_y_faces()
        for mask, a, shift in ((open_x[1:-1], self._a_x, (1, 0)), (open_y[:, 1:-1], self._a_y, (0, 1))):
            i, j = np.nonzero(mask)
            left = index[i, j]
            right = index[i + shift[0], j + shift[1]]
            for p, q in ((left, right), (right, left)):
                rows += [p, p]
                cols += [q, p]
                vals += [np.full(p.size, a), np.full(p.size, -a)]
        n = int(self._fluid.sum())
        matrix = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
        matrix = matrix.tolil()
        matrix[0, :] = 0.0
        matrix[0, 0] = 1.0
        return matrix.tocsr()

    def solve(self, netflow: np.ndarray, dt: float, rho: float = 1.0) -> np.ndarray:
        """Pressure ``(nx, ny)`` for the cell net outflows ``netflow`` of the face velocities u*."""
        check_real("dt", dt, low=0.0, low_open=True)
        check_real("rho", rho, low=0.0, low_open=True)
        rhs = check_finite_array("netflow", netflow, shape=(self.mesh.nx, self.mesh.ny)) * (rho / dt)
        if self.method == "dct":
            p_hat = scipy.fft.dctn(rhs, type=2, norm="ortho") * self._inverse_eigenvalues
            pressure = scipy.fft.idctn(p_hat, type=2, norm="ortho")
            return pressure - pressure.mean()
        b = rhs[self._fluid]
        b[0] = 0.0
        pressure = np.zeros((self.mesh.nx, self.mesh.ny))
        solution = self._lu.solve(b)
        pressure[self._fluid] = solution - solution.mean()
        return pressure

    def correct(self, u_face: np.ndarray, v_face: np.ndarray, pressure: np.ndarray, dt: float,
                rho: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Face velocities after the correction ``u_e = u_e* - (dt/rho)(p_E - p_P)/dx`` on open faces."""
        mesh = self.mesh
        u_star = check_finite_array("u_face", u_face, shape=(mesh.nx + 1, mesh.ny))
        v_star = check_finite_array("v_face", v_face, shape=(mesh.nx, mesh.ny + 1))
        p = check_finite_array("pressure", pressure, shape=(mesh.nx, mesh.ny))
        check_real("dt", dt, low=0.0, low_open=True)
        check_real("rho", rho, low=0.0, low_open=True)
        _, open_x, open_y = mesh.open_face_points
        u_new = np.empty(u_star.shape)
        v_new = np.empty(v_star.shape)
        corrected_face_velocities(u_star, v_star, p, open_x, open_y, dt / rho, mesh.dx, mesh.dy, u_new, v_new)
        return u_new, v_new

    def project(self, u_face: np.ndarray, v_face: np.ndarray, dt: float,
                rho: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pressure step and face correction: returns ``(pressure, u_face_new, v_face_new)``."""
        pressure = self.solve(self.mesh.divergence(u_face, v_face), dt, rho)
        u_new, v_new = self.correct(u_face, v_face, pressure, dt, rho)
        return pressure, u_new, v_new
