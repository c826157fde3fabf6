"""The 1-D solvers report their time to the reporter of the enclosing ``reporting`` block (what the CPM
commands' progress bars follow), in order, up to the end time; without a block nothing is reported."""

import numpy as np
import pytest

from partflow import progress
from partflow.cases.cpm_scalar import run_scalar_case
from partflow.cases.cpm_systems import run_shock_tube


@pytest.mark.parametrize("method", ["cpm", "upwind", "vanleer"])
def test_shock_tube_runs_report_their_time_up_to_the_end(method):
    times = []
    with progress.reporting(times.append):
        run_shock_tube("tube1", method, 21, t_end=0.1)
    assert len(times) > 1 and np.all(np.diff(times) >= 0.0)
    assert times[-1] == pytest.approx(0.1)


def test_scalar_cpm_reports_after_its_kernel():
    times = []
    with progress.reporting(times.append):
        run_scalar_case("advection", "cpm", 33)
    assert times and times[-1] > 0.0


def test_without_a_block_nothing_is_reported_and_blocks_nest():
    progress.report(1.0)  # no reporter: nothing happens
    outer, inner = [], []
    with progress.reporting(outer.append):
        with progress.reporting(inner.append):
            progress.report(2.0)
        progress.report(3.0)
    assert (outer, inner) == ([3.0], [2.0])
