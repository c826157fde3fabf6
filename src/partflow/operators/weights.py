"""The kernel weight of the seed (Hwang's slide "Velocity Diffusion")."""

from __future__ import annotations

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.validation import check_finite_array, check_real


def weight(r: np.ndarray | float, r_e: float) -> np.ndarray:
    """``w(r, r_e) = r_e/r - 1`` for ``0 < r <= r_e``, else 0 (MPS weight; singular at r -> 0).

    ``r`` must be non-negative; the result has the shape of ``r``.
    """
    radius = check_real("r_e", r_e, low=0.0, low_open=True)
    dist = check_finite_array("r", r)
    if np.any(dist < 0):
        raise InvalidArgumentError(f"r must be non-negative, got minimum {dist.min():g}; allowed range [0, inf)")
    out = np.zeros_like(dist)
    inside = (dist > 0) & (dist <= radius)
    with np.errstate(over="ignore"):
        out[inside] = radius / dist[inside] - 1.0
    return out
