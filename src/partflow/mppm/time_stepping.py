"""Time-step limits of MPPM, reported with every step.

* Convection (particles move, so the limit is on the displacement per step):
  ``dt <= cfl * h_p / max|u|`` with ``h_p`` the nominal particle spacing.
* Explicit diffusion ``u* = u + dt nu L u`` (Hwang's slide "Projection method", step 1): with
  Gershgorin discs, ``dt <= 2 / (nu max_i (|L_ii| + sum_{j != i} |L_ij|))``. For PS the fluid
  block of ``L`` is a positive diagonal times a symmetric negative semi-definite matrix, so its
  eigenvalues are real and non-positive and the bound guarantees stability. For SD the matrix is
  not an M-matrix and may have complex eigenvalues, so the bound is only nominal; the measured
  largest stable diffusion number on evolved clouds is in ``reports/cavity.md``.
* Semi-implicit diffusion ``(I - dt nu L_ff) u* = u + dt nu L_fw u_w`` has no diffusion limit.

The diffusion number is ``D = nu dt / h_p^2``.
"""

from __future__ import annotations

import scipy.sparse as sp

from partflow.errors import InvalidArgumentError
from partflow.mppm.impl.diffusion import max_row_abs_sum
from partflow.operators import PaddedLaplacian
from partflow.validation import check_integer, check_real


def convective_time_step(spacing: float, speed: float, cfl: float) -> float:
    """``cfl * spacing / speed`` (``speed`` floored at 1e-12)."""
    h = check_real("spacing", spacing, low=0.0, low_open=True)
    c = check_real("cfl", cfl, low=0.0, high=1.0, low_open=True)
    return c * h / max(check_real("speed", speed, low=0.0), 1e-12)


def explicit_diffusion_limit(laplacian: sp.spmatrix | PaddedLaplacian, viscosity: float,
                             rows: int | None = None) -> float:
    """Gershgorin bound ``2 / (nu max_i (|L_ii| + sum_{j != i} |L_ij|))`` for explicit diffusion
    (Hwang's slide "Projection method", step 1), over the first ``rows`` rows (default: all), e.g.
    the fluid rows of a fluid + wall Laplacian (a scipy.sparse matrix or the solver's
    :class:`~partflow.operators.PaddedLaplacian`)."""
    nu = check_real("viscosity", viscosity, low=0.0, low_open=True)
    if isinstance(laplacian, PaddedLaplacian):
        starts, ends, data = laplacian.starts, laplacian.ends, laplacian.data
    elif sp.issparse(laplacian):
        matrix = laplacian.tocsr()
        starts, ends, data = matrix.indptr[:-1], matrix.indptr[1:], matrix.data
    else:
        raise InvalidArgumentError(f"laplacian must be a scipy.sparse matrix, got {type(laplacian).__name__}")
    count = starts.size if rows is None else check_integer("rows", rows, minimum=1, maximum=starts.size)
    return 2.0 / (nu * max_row_abs_sum(starts, ends, data, count))


def diffusion_number(viscosity: float, dt: float, spacing: float) -> float:
    """``D = nu dt / h_p^2``."""
    return viscosity * dt / (spacing * spacing)
