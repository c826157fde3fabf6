"""Statistics of the step ensemble study: the Welch interval of a mesh change and the thread record."""

import math

import numpy as np
import pytest
from scipy import stats

from partflow.mppm.solver import State
from partflow.verification.studies.step_common import run_threads
from partflow.verification.studies.step_ensemble import _mean_and_error, _welch_half_width


def test_welch_half_width_matches_scipy_for_equal_means():
    """With equal means the relative change's interval is Welch's interval of the difference / mean."""
    fine, coarse = [9.0, 10.0, 11.0, 10.0], [9.5, 10.5, 10.0]
    error, dof, half = _welch_half_width(_mean_and_error(fine), _mean_and_error(coarse))
    test = stats.ttest_ind(fine, coarse, equal_var=False)
    low, high = test.confidence_interval(0.95)
    assert half * 10.0 == pytest.approx((high - low) / 2, rel=1e-12)
    assert dof == pytest.approx(test.df, rel=1e-12)
    assert error * 10.0 == pytest.approx(math.hypot(np.std(fine, ddof=1) / 2, np.std(coarse, ddof=1) / math.sqrt(3)))


def test_mean_and_error_leaves_out_failed_members():
    mean, std, error, count = _mean_and_error([1.0, math.nan, 3.0])
    assert (mean, count) == (2.0, 2) and std == pytest.approx(math.sqrt(2)) and error == pytest.approx(1.0)
    assert _mean_and_error([math.nan])[3] == 0


def _state(step, stretches):
    state = State(positions=np.zeros((1, 2)), velocities=np.zeros((1, 2)), u_face=np.zeros((2, 1)),
                  v_face=np.zeros((1, 2)), pressure=np.zeros((1, 1)))
    state.step = step
    state.provenance = [{"from_step": a, "to_step": b, **({"threads": t} if t else {})} for a, b, t in stretches]
    return state


@pytest.mark.parametrize("stretches, step, expected", [
    ([(0, 10, 2)], 10, "2"),
    ([(0, 4, 16), (4, 10, 4)], 10, "4 (6 steps), 16 (4 steps)"),
    ([(0, 4, None), (4, 10, 2)], 10, "2 (6 steps), not recorded (4 steps)"),
    ([(0, 10, None)], 10, "not recorded"),
])
def test_run_threads(stretches, step, expected):
    assert run_threads(_state(step, stretches)) == expected
