"""Scalar CPM respects the mirror symmetry ``(x, u) -> (-x, -u)`` of Burgers' equation.

Two defects broke it (full-size ``cpm_burgers``: the sine's stationary shock drifted to
``0.5 - 2.8e-7`` at N = 512, the CPM order fell to 1.74): the left-to-right greedy choice of
merge pairs, and a third particle meeting a new shock at the same point left regular for one
step (the shock's first step then used the states of the left pair only).
"""

import math

import numpy as np
import pytest

from partflow.cpm import ScalarCPM, sample_particles
from partflow.cpm.impl import scalar_kernels
from partflow.systems.scalar import BURGERS


@pytest.mark.parametrize("count", [32, 512])
def test_sine_shock_stays_at_its_symmetry_point(count):
    x, u, _ = sample_particles(BURGERS, lambda x: np.sin(2 * math.pi * x), 0, 1, count, periodic=True)
    solver = ScalarCPM(BURGERS, x, u, x_left=0, x_right=1, add_spacing=2 / count, boundary="periodic")
    solver.advance(0.3)
    (xs, ul, ur), = solver.shocks()
    assert abs(xs - 0.5) < 1e-12
    assert ul == pytest.approx(-ur, abs=1e-12)


def test_three_particles_meeting_at_once_make_one_stationary_shock():
    solver = ScalarCPM(BURGERS, np.array([-2.0, -1.0, 0.0, 1.0, 2.0]), np.array([1.0, 1.0, 0.0, -1.0, -1.0]),
                       x_left=-3.0, x_right=3.0, add_spacing=2.0)
    solver.advance(1.5)
    assert solver.shocks() == [(0.0, 1.0, -1.0)]
    assert solver.stats.shocks_created == 1 and solver.stats.absorbed == 1


def test_merges_of_a_compressing_ramp_keep_its_mirror_symmetry():
    x = np.linspace(-0.5, 0.5, 11)
    solver = ScalarCPM(BURGERS, x, -x, x_left=-1.0, x_right=1.0, add_spacing=0.2, merge_spacing=0.05,
                       merge_jump=1.0)
    solver.advance(0.6)
    assert solver.stats.merges > 0
    assert np.max(np.abs(solver.positions + solver.positions[::-1])) < 1e-14
    assert np.max(np.abs(solver.values + solver.values[::-1])) < 1e-14


@pytest.mark.parametrize("count", range(1, 12))
def test_merge_selection_is_mirror_symmetric_and_spaced(count):
    n = count + 3  # candidate pairs 1 .. n - 3
    x = np.arange(n) * 1e-3
    chosen = scalar_kernels._merge_selection(x, -x, np.zeros(n, dtype=np.int64), n, 1e-2, 1.0)
    assert sorted(n - 2 - chosen) == sorted(chosen)
    assert np.all(np.diff(chosen) >= 3)
    assert chosen.size >= (count + 2) // 3 - 1
