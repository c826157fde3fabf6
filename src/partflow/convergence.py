"""Observed order of accuracy, Richardson extrapolation and the Grid Convergence Index.

The observed order of a sequence of errors ``e(h)`` is the least-squares slope of
``log e`` against ``log h`` over the finest levels (scikit-fem style ``polyfit`` slopes).
The Grid Convergence Index follows Celik et al. (2008), "Procedure for estimation and
reporting of uncertainty due to discretization in CFD applications", J. Fluids Eng.
130:078001, steps 1-5 of its Section 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.validation import check_finite_array, check_integer, check_real


def observed_order(sizes: np.ndarray, errors: np.ndarray, *, finest: int | None = None) -> float:
    """Least-squares order ``p`` in ``e = C h^p`` over the ``finest`` smallest ``h``.

    ``sizes`` are the mesh sizes (or particle spacings) ``h``; ``errors`` are positive error
    norms. With ``finest=None`` every level is used. A negative ``p`` means divergence.
    """
    h = check_finite_array("sizes", sizes, ndim=1)
    e = check_finite_array("errors", errors, ndim=1, shape=(h.size,))
    if h.size < 2:
        raise InvalidArgumentError(f"sizes has {h.size} level(s); at least 2 are needed for an order")
    if np.any(h <= 0) or np.any(e <= 0):
        raise InvalidArgumentError("sizes and errors must be positive to fit an order on log-log axes")
    _check_distinct(h)
    order = np.argsort(h)
    count = h.size if finest is None else check_integer("finest", finest, minimum=2, maximum=h.size)
    pick = order[:count]
    slope, _ = np.polyfit(np.log(h[pick]), np.log(e[pick]), 1)
    return float(slope)


def _check_distinct(h: np.ndarray) -> None:
    if np.unique(h).size != h.size:
        raise InvalidArgumentError(f"sizes = {h.tolist()} must be distinct (repeated sizes give no order)")


def pairwise_orders(sizes: np.ndarray, errors: np.ndarray) -> np.ndarray:
    """Orders between consecutive levels, ``log(e_k/e_{k+1}) / log(h_k/h_{k+1})``.

    Sizes must be positive and distinct and errors positive, so every entry is finite.
    """
    h = check_finite_array("sizes", sizes, ndim=1)
    e = check_finite_array("errors", errors, ndim=1, shape=(h.size,))
    if np.any(h <= 0) or np.any(e <= 0):
        raise InvalidArgumentError("sizes and errors must be positive to compute pairwise orders")
    _check_distinct(h)
    return np.log(e[:-1] / e[1:]) / np.log(h[:-1] / h[1:])


@dataclass(frozen=True)
class GridConvergence:
    """Result of the three-grid procedure of Celik et al. (2008).

    Index 1 is the finest grid. ``gci_fine`` is GCI_21 of Celik et al. (eq. 5) and
    ``gci_coarse`` the same index for the coarser pair, GCI_32 = Fs e_a32 / (r32^p - 1); both
    are fractions (0.0217 = 2.17 %).
    """

    order: float
    extrapolated: float
    approximate_relative_error: float
    extrapolated_relative_error: float
    gci_fine: float
    gci_coarse: float
    refinement_ratio_21: float
    refinement_ratio_32: float
    oscillatory: bool


def representative_cell_size(cell_count: float, domain_measure: float, dimension: int) -> float:
    """``h = (measure / N)^(1/d)``, Celik et al. (2008) eq. (1)."""
    n = check_real("cell_count", cell_count, low=0.0, low_open=True)
    a = check_real("domain_measure", domain_measure, low=0.0, low_open=True)
    d = check_integer("dimension", dimension, minimum=1, maximum=3)
    return (a / n) ** (1.0 / d)


def grid_convergence_index(h: tuple[float, float, float], phi: tuple[float, float, float], *,
                           safety_factor: float = 1.25, tolerance: float = 1e-12,
                           max_iterations: int = 200) -> GridConvergence:
    """Celik et al. (2008) GCI for three solutions ``phi = (phi1, phi2, phi3)`` on ``h1 < h2 < h3``.

    The apparent order solves ``p = |ln|eps32/eps21| + q(p)| / ln r21`` with
    ``q(p) = ln((r21^p - s)/(r32^p - s))`` and ``s = sign(eps32/eps21)`` by fixed-point
    iteration (their eqs. 3a-3c); then ``phi_ext = (r21^p phi1 - phi2)/(r21^p - 1)`` and
    ``GCI_fine = Fs e_a21 / (r21^p - 1)`` with ``e_a21 = |(phi1 - phi2)/phi1|``.
    """
    hh = [float(v) for v in check_finite_array("h", h, shape=(3,))]
    pp = [float(v) for v in check_finite_array("phi", phi, shape=(3,))]
    check_real("safety_factor", safety_factor, low=1.0)
    check_real("tolerance", tolerance, low=0.0, low_open=True)
    check_integer("max_iterations", max_iterations, minimum=1)
    if pp[0] == 0.0 or pp[1] == 0.0:
        raise InvalidArgumentError(f"phi = {tuple(pp)}: phi1 and phi2 must be non-zero for relative errors")
    if not (0 < hh[0] < hh[1] < hh[2]):
        raise InvalidArgumentError(f"h = {tuple(hh)} must satisfy 0 < h1 < h2 < h3 (index 1 is the finest grid)")
    r21, r32 = hh[1] / hh[0], hh[2] / hh[1]
    eps21, eps32 = pp[1] - pp[0], pp[2] - pp[1]
    if eps21 == 0.0 or eps32 == 0.0:
        raise InvalidArgumentError(f"phi = {tuple(pp)} has equal consecutive values; the order is undefined")
    ratio = eps32 / eps21
    s = math.copysign(1.0, ratio)
    if abs(ratio) == 1.0 and r21 == r32:
        raise InvalidArgumentError(f"phi = {tuple(pp)} changes by equal steps on uniformly refined grids: "
                                   "the apparent order is zero and no extrapolation exists")
    # First guess from the leading term, kept away from p = 0 where q(p) is 0/0.
    p = max(abs(math.log(abs(ratio))) / math.log(r21), 0.5)
    for _ in range(max_iterations):
        q = math.log((r21**p - s) / (r32**p - s))
        p_new = abs(math.log(abs(ratio)) + q) / math.log(r21)
        if abs(p_new - p) < tolerance:
            p = p_new
            break
        p = p_new
    else:
        raise InvalidArgumentError("the apparent-order iteration did not converge; check the three solutions")
    extrapolated = (r21**p * pp[0] - pp[1]) / (r21**p - 1.0)
    e_a21 = abs((pp[0] - pp[1]) / pp[0])
    e_a32 = abs((pp[1] - pp[2]) / pp[1])
    e_ext21 = abs((extrapolated - pp[0]) / extrapolated)
    return GridConvergence(
        order=p, extrapolated=extrapolated, approximate_relative_error=e_a21,
        extrapolated_relative_error=e_ext21,
        gci_fine=safety_factor * e_a21 / (r21**p - 1.0),
        gci_coarse=safety_factor * e_a32 / (r32**p - 1.0),
        refinement_ratio_21=r21, refinement_ratio_32=r32, oscillatory=s < 0)
