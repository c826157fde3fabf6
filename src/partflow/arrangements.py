"""Particle arrangements of the seed's operator studies (Hwang's slide "Analysis of Laplacian operator")."""

from __future__ import annotations

import numpy as np

from partflow.validation import check_integer, check_real


def perturbed_lattice(n_cells: int, alpha: float, seed: int, dimension: int) -> np.ndarray:
    """``x_i = ((i - 1) + alpha (xi_i - 0.5)) / n_C`` for ``i = 1..n_C``, xi ~ U[0, 1).

    In 2-D the same formula is applied in each direction with an independent ``xi`` per particle
    and direction, giving ``n_C^2`` particles ordered row-major (x slowest). ``seed`` feeds
    ``numpy.random.default_rng``. Returns an ``(n, dimension)`` array in ``[-alpha/2n, 1)``.
    """
    n = check_integer("n_cells", n_cells, minimum=2)
    a = check_real("alpha", alpha, low=0.0, high=1.0, high_open=True)
    s = check_integer("seed", seed, minimum=0)
    d = check_integer("dimension", dimension, minimum=1, maximum=2)
    rng = np.random.default_rng(s)
    index = np.arange(n, dtype=np.float64)
    if d == 1:
        base = index[:, None]
    else:
        gx, gy = np.meshgrid(index, index, indexing="ij")
        base = np.column_stack([gx.ravel(), gy.ravel()])
    return (base + a * (rng.random(base.shape) - 0.5)) / n
