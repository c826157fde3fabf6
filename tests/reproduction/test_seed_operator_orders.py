"""Reproduction of the seed's operator-consistency findings (slide "Analysis of Laplacian operator").

polyfit slopes of log(error) against log(h) over n_C = 32, 64, 128 at alpha = 0.3 (2-D), within
the bands the seed's tables show: SD gradient 2, SD Laplacian 1, PS Laplacian -1, PS gradient 0.
"""

import numpy as np
import pytest

from partflow.verification.studies.operators import operator_errors

LEVELS = (32, 64, 128)


@pytest.fixture(scope="module")
def errors():
    return {n: operator_errors(2, n, 0.3, 1, 3.1) for n in LEVELS}


@pytest.mark.parametrize(("column", "low", "high"), [
    ("SD_phi_x", 1.7, 2.3), ("SD_phi_y", 1.7, 2.3), ("SD_lap", 0.7, 1.3),
    ("PS_lap", -1.3, -0.7), ("PS_phi_x", -0.3, 0.3),
])
def test_observed_order_matches_seed_behaviour(errors, column, low, high):
    h = 1.0 / np.array(LEVELS)
    e = np.array([errors[n][column] for n in LEVELS])
    slope = np.polyfit(np.log(h), np.log(e), 1)[0]
    assert low <= slope <= high
