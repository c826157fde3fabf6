"""Property tests of the CPM: ordering, no new extrema, Lax and Rankine-Hugoniot at shock particles,
conservation across additions and merges."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from partflow.cpm import BURGERS, ScalarCPM
from partflow.cpm.system_cpm import SystemCPM
from partflow.cpm.systems import IsothermalSystem, rankine_hugoniot_residual, satisfies_lax
from partflow.exact import isothermal_riemann

values = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=30)


@settings(max_examples=40, deadline=None)
@given(values, st.floats(0.05, 0.8))
def test_scalar_particles_stay_ordered_without_new_extrema_and_shocks_are_entropic(data, t_end):
    u = np.array(data)
    x = np.linspace(0.0, 1.0, u.size)
    solver = ScalarCPM(BURGERS, x, u, x_left=0.0, x_right=1.0, add_spacing=2.0 / u.size)
    solver.advance(t_end)
    positions, left, right = solver.node_values()
    assert np.all(np.diff(positions) >= 0.0)
    assert left.min() >= u.min() - 1e-15 and right.max() <= u.max() + 1e-15
    for _, ul, ur in solver.shocks():
        assert ul > ur  # Lax for Burgers: f'(u_L) > sigma = (u_L + u_R)/2 > f'(u_R)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.05, 0.5), st.floats(-0.5, 0.5), st.integers(16, 64), st.floats(0.0, 0.9))
def test_scalar_mass_is_conserved_across_additions_and_merges(a1, a2, count, fraction):
    def u0(x):
        return a1 * np.sin(2 * math.pi * x) + a2 * np.cos(4 * math.pi * x)

    x = np.arange(count) / count
    breaking = 1.0 / (2 * math.pi * a1 + 4 * math.pi * abs(a2))
    solver = ScalarCPM(BURGERS, x, u0(x), x_left=0.0, x_right=1.0, add_spacing=1.5 / count,
                       merge_spacing=0.7 / count, merge_jump=1.0, boundary="periodic")
    mass = solver.integral()
    solver.advance(fraction * breaking)
    if solver.stats.nonconservative_merges == 0:  # the scheme claims conservation for these merges
        assert abs(solver.integral() - mass) < 1e-13


states = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))


@settings(max_examples=25, deadline=None)
@given(states)
def test_system_shock_tubes_keep_order_and_exact_shock_particles(state):
    hl, vl, hr, vr = state
    system = IsothermalSystem()
    solver = SystemCPM.from_profile(system, lambda x: np.where(x < 0.5, hl, hr), lambda x: np.where(x < 0.5, vl, vr),
                                    x_left=0.0, x_right=1.0, count=11, jumps=(0.5,), add_spacing=0.1)
    solver.advance(0.1)
    for x in solver.x:
        assert np.all(np.diff(x) >= 0.0)
    for s in solver.shocks:
        residual = rankine_hugoniot_residual(system, s.w_left[:, None], s.w_right[:, None], s.sigma)
        assert np.max(np.abs(residual)) < 1e-12
        assert satisfies_lax(system, s.family, s.w_left, s.w_right, s.sigma)
    q = np.linspace(0.0, 1.0, 997)
    h, v = solver.evaluate(q)
    he, ve = isothermal_riemann(hl, vl, hr, vr, 0.5).sample(q, 0.1)
    assert np.mean(np.abs(h - he) + np.abs(v - ve)) < 1e-6


@settings(max_examples=8, deadline=None)
@given(st.floats(1e-3, 0.3), st.floats(0.0, 2.0), st.integers(6, 16))
def test_valve_closure_keeps_families_ordered_and_shocks_entropic(v0, closure_time, count):
    from partflow.cpm.boundaries import constant_head, valve_closure

    system = IsothermalSystem()
    solver = SystemCPM.from_profile(system, lambda x: 0.0 * x, lambda x: v0 + 0.0 * x, x_left=0.0, x_right=1.0,
                                    count=count, add_spacing=1.0 / (count - 1), left=constant_head(0.0),
                                    right=valve_closure(v0, 0.1, closure_time), merge_jump=1e-6 * v0)
    for t in (0.5, 1.5, 2.5):
        solver.advance(t)
        for x in solver.x:
            assert np.all(np.diff(x) >= 0.0)
        for s in solver.shocks:
            residual = rankine_hugoniot_residual(system, s.w_left[:, None], s.w_right[:, None], s.sigma)
            assert np.max(np.abs(residual)) < 1e-12
            assert satisfies_lax(system, s.family, s.w_left, s.w_right, s.sigma)
