"""Observed order, pairwise orders and the Grid Convergence Index (Celik et al. 2008)."""

import numpy as np
import pytest

from partflow import InvalidArgumentError
from partflow.convergence import (
    grid_convergence_index,
    observed_order,
    pairwise_orders,
    representative_cell_size,
)


def test_celik_worked_example():
    """Celik et al. (2008), Table 1 column phi_1: N = 18000, 8000, 4500 cells in 2-D."""
    h = tuple(representative_cell_size(n, 1.0, 2) for n in (18000, 8000, 4500))
    result = grid_convergence_index(h, (6.063, 5.972, 5.863))
    assert result.order == pytest.approx(1.534, abs=5e-4)
    assert result.extrapolated == pytest.approx(6.1685, abs=5e-4)
    assert result.gci_fine == pytest.approx(0.0217, abs=5e-5)
    assert result.refinement_ratio_21 == pytest.approx(1.5)
    assert result.refinement_ratio_32 == pytest.approx(4 / 3)
    assert not result.oscillatory


def test_gci_recovers_known_order():
    h = (0.01, 0.02, 0.04)
    phi = tuple(1.0 + 0.3 * v**2 for v in h)
    result = grid_convergence_index(h, phi)
    assert result.order == pytest.approx(2.0, rel=1e-9)
    assert result.extrapolated == pytest.approx(1.0, rel=1e-12)


def test_observed_order_uses_finest_levels():
    h = np.array([1 / 8, 1 / 16, 1 / 32, 1 / 64])
    e = np.array([1.0, 0.5, 0.5 / 4, 0.5 / 16])
    assert observed_order(h, e, finest=3) == pytest.approx(2.0)
    assert observed_order(h, e) < 2.0
    np.testing.assert_allclose(pairwise_orders(h, e), [1.0, 2.0, 2.0])


def test_bad_input():
    with pytest.raises(InvalidArgumentError, match="must satisfy 0 < h1 < h2 < h3"):
        grid_convergence_index((0.2, 0.1, 0.05), (1.0, 2.0, 3.0))
    with pytest.raises(InvalidArgumentError, match="equal consecutive values"):
        grid_convergence_index((0.1, 0.2, 0.4), (1.0, 1.0, 2.0))
    with pytest.raises(InvalidArgumentError, match="positive"):
        observed_order(np.array([0.1, 0.2]), np.array([0.0, 1.0]))
    with pytest.raises(InvalidArgumentError, match=r"errors has shape \(3,\), expected \(2\)"):
        observed_order(np.array([0.1, 0.2]), np.array([1.0, 2.0, 3.0]))
    with pytest.raises(InvalidArgumentError, match=r"finest = 5 is outside the allowed range \[2, 2\]"):
        observed_order(np.array([0.1, 0.2]), np.array([1.0, 2.0]), finest=5)
    with pytest.raises(InvalidArgumentError, match="cell_count = 0"):
        representative_cell_size(0, 1.0, 2)
    with pytest.raises(InvalidArgumentError, match="phi1 and phi2 must be non-zero"):
        grid_convergence_index((0.1, 0.2, 0.4), (0.0, 0.1, 0.3))
    with pytest.raises(InvalidArgumentError, match="equal steps"):
        grid_convergence_index((0.1, 0.2, 0.4), (1.0, 2.0, 3.0))
    with pytest.raises(InvalidArgumentError, match="max_iterations must be an integer"):
        grid_convergence_index((0.1, 0.2, 0.4), (1.0, 1.5, 3.0), max_iterations="a")
    with pytest.raises(InvalidArgumentError, match="tolerance = -1"):
        grid_convergence_index((0.1, 0.2, 0.4), (1.0, 1.5, 3.0), tolerance=-1.0)
    with pytest.raises(InvalidArgumentError, match="must be distinct"):
        pairwise_orders(np.array([0.1, 0.1, 0.05]), np.array([1.0, 2.0, 3.0]))
    with pytest.raises(InvalidArgumentError, match="must be distinct"):
        observed_order(np.array([0.1, 0.1, 0.05]), np.array([1.0, 2.0, 3.0]))
