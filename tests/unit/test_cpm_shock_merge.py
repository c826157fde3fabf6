"""Scalar CPM merges two shocks where their paths cross, and the merged shock moves with the
Rankine-Hugoniot speed of the outer states.

The defect this guards against: shocks that touched were merged at the midpoint of their positions
after the step, and the step was never cut at a shock-shock meeting, so the shocks passed through each
other by up to ``(sigma_1 - sigma_2) dt``; for ``u0 = 2 | 1.6 | 0`` the merged shock was off by
3.9e-3 (N = 30) and 1.2e-4 (N = 120) at t = 1, and the mass by twice that.
"""

import math

import numpy as np
import pytest

from partflow.cases.cpm_scalar import MERGE_JUMPS, MERGE_STATES, SCALAR_CASES, run_scalar_case
from partflow.cpm import ScalarCPM, sample_particles
from partflow.errors import InvalidArgumentError, SimulationBlowUpError
from partflow.exact import burgers_merging_shocks, burgers_merging_shocks_positions
from partflow.systems.scalar import BURGERS

#: where the merged shock of MERGE_STATES / MERGE_JUMPS is at t = 1, worked by hand: speeds 1.8 and 0.8
#: meet at t = 0.4371 / 1.0, x = 1.8 * 0.4371; then speed (2 + 0)/2 = 1 for 1 - 0.4371
MERGED_AT_1 = 1.8 * 0.4371 + 1.0 * (1.0 - 0.4371)


def merge_solver(count: int) -> ScalarCPM:
    case = SCALAR_CASES["merge"]
    x, u, shocks = sample_particles(BURGERS, case.initial, case.x_left, case.x_right, count, jumps=case.jumps)
    return ScalarCPM(BURGERS, x, u, x_left=case.x_left, x_right=case.x_right,
                     add_spacing=2.0 * (case.x_right - case.x_left) / count, shocks=shocks,
                     inflow_left=case.inflow_left)


def test_exact_merging_shocks_from_the_rankine_hugoniot_speeds():
    assert burgers_merging_shocks_positions(1.0, states=MERGE_STATES, jumps=MERGE_JUMPS) == [
        pytest.approx(MERGED_AT_1, abs=1e-15)]
    assert burgers_merging_shocks_positions(0.2, states=MERGE_STATES, jumps=MERGE_JUMPS) == [
        pytest.approx(0.36, abs=1e-15), pytest.approx(0.4371 + 0.16, abs=1e-15)]
    u = burgers_merging_shocks(np.array([0.3, 0.5, 0.7]), 0.2, states=MERGE_STATES, jumps=MERGE_JUMPS)
    assert u.tolist() == [2.0, 1.6, 0.0]
    with pytest.raises(InvalidArgumentError, match="states"):
        burgers_merging_shocks_positions(1.0, states=(1.0, 1.6, 0.0), jumps=MERGE_JUMPS)
    with pytest.raises(InvalidArgumentError, match="jumps"):
        burgers_merging_shocks_positions(1.0, states=MERGE_STATES, jumps=(0.5, 0.1))


@pytest.mark.parametrize("count", [5, 30, 60, 120, 480])
def test_merged_shock_is_exact_and_mass_is_conserved(count):
    solver = merge_solver(count)
    start = solver.integral()
    solver.advance(1.0)
    (xs, ul, ur), = solver.shocks()
    assert abs(xs - MERGED_AT_1) < 1e-12
    assert (ul, ur) == (2.0, 0.0)
    assert solver.stats.shock_merges == 1
    # inflow f(2) = 2 at x = -1, outflow f(0) = 0 at x = 2
    assert abs(solver.integral() - start - 2.0) < 1e-12


@pytest.mark.parametrize("count", [5, 33, 129])
def test_merge_case_l1_is_round_off(count):
    assert run_scalar_case("merge", "cpm", count).l1 < 1e-12


def test_merge_does_not_depend_on_where_advance_stops():
    once, often = merge_solver(60), merge_solver(60)
    once.advance(1.0)
    for t in np.arange(1, 201) * 0.005:
        often.advance(float(t))
    assert often.time == once.time
    assert abs(once.shocks()[0][0] - often.shocks()[0][0]) < 1e-12
    assert abs(once.integral() - often.integral()) < 1e-12


def test_shocks_that_become_adjacent_within_a_step_merge_where_their_paths_cross():
    # one step of 0.5: shock 1 (speed 1.8) absorbs the regular particle between the shocks, then passes
    # shock 2 (speed 0.8); the paths cross at t = 0.1, x = 0.18; then speed 1 for 0.4
    solver = ScalarCPM(BURGERS, np.array([-1.0, 0.05, 1.0]), np.array([2.0, 1.6, 0.0]), x_left=-2.0, x_right=3.0,
                       add_spacing=10.0, dt_max=0.5, shocks=[(0.0, 2.0, 1.6), (0.1, 1.6, 0.0)])
    solver.advance(0.5)
    assert solver.stats.steps == 1
    (xs, ul, ur), = solver.shocks()
    assert abs(xs - 0.58) < 1e-14
    assert (ul, ur) == (2.0, 0.0)


def test_shocks_merging_across_the_periodic_seam_merge_exactly():
    # shocks 0.5 | 0 at x = 0.01 (speed 0.25) and 1 | 0.5 at x = 0.99 (speed 0.75) meet at t = 0.04 at
    # x = 1.02 = 0.02 (mod 1), after the second crossed the seam; then speed 0.5 for 0.16
    solver = ScalarCPM(BURGERS, np.array([0.3, 0.7]), np.array([0.0, 1.0]), x_left=0.0, x_right=1.0,
                       add_spacing=0.1, boundary="periodic", shocks=[(0.01, 0.5, 0.0), (0.99, 1.0, 0.5)])
    solver.advance(0.2)
    (xs, ul, ur), = solver.shocks()
    assert abs(xs - 0.1) < 1e-14
    assert (ul, ur) == (1.0, 0.0)


def test_shocks_touching_on_the_periodic_seam_raise():
    solver = ScalarCPM(BURGERS, np.array([0.3, 0.7]), np.array([0.0, 1.0]), x_left=0.0, x_right=1.0,
                       add_spacing=0.1, boundary="periodic", shocks=[(0.0, 0.5, 0.0), (1.0 - 1e-14, 1.0, 0.5)])
    with pytest.raises(SimulationBlowUpError, match="two shocks merge, on the periodic seam"):
        solver.advance(0.1)


def _smooth_modes(x: np.ndarray) -> np.ndarray:
    return np.sin(2 * math.pi * x) + 0.5 * np.sin(4 * math.pi * x + 1) + 0.3 * np.cos(6 * math.pi * x + 0.4)


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="a shock in smooth data moves by Heun's rule over steps that also absorb particles "
                   "(the ghost-line states have a kink at each one), so its path depends on the step sizes by "
                   "~1e-6 at N = 256 before any merge; the merge itself no longer adds 2e-4")
def test_smooth_shocks_do_not_depend_on_where_advance_stops():
    count = 256
    results = []
    for calls in (1, 48):
        x, u, _ = sample_particles(BURGERS, _smooth_modes, 0.0, 1.0, count, periodic=True)
        solver = ScalarCPM(BURGERS, x, u, x_left=0.0, x_right=1.0, add_spacing=2.0 / count, boundary="periodic")
        for t in np.linspace(0.0, 0.24, calls + 1)[1:]:
            solver.advance(float(t))
        results.append(([s[0] for s in solver.shocks()], solver.integral()))
    (once, mass_once), (often, mass_often) = results
    assert len(once) == len(often)
    assert max(abs(a - b) for a, b in zip(once, often, strict=True)) < 1e-12
    assert abs(mass_once - mass_often) < 1e-12
