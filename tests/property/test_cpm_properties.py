"""Property tests of the CPM: ordering, no new extrema, Lax and Rankine-Hugoniot at shock particles,
conservation across additions and merges."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from partflow.cases.cpm_systems import run_shock_tube
from partflow.cpm import ScalarCPM
from partflow.cpm.system_cpm import SystemCPM
from partflow.errors import PartflowError
from partflow.exact import isothermal_riemann
from partflow.systems.characteristic import IsothermalSystem, rankine_hugoniot_residual, satisfies_lax
from partflow.systems.scalar import BURGERS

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


def _assert_ordered_and_entropic(solver):
    """Each family's particles in order; every shock particle on Rankine-Hugoniot to round-off and Lax."""
    for x in solver.x:
        assert np.all(np.diff(x) >= 0.0)
    for s in solver.shocks:
        residual = rankine_hugoniot_residual(solver.system, s.w_left[:, None], s.w_right[:, None], s.sigma)
        assert np.max(np.abs(residual)) < 1e-12
        assert satisfies_lax(solver.system, s.family, s.w_left, s.w_right, s.sigma)


@settings(max_examples=25, deadline=None)
@given(states)
def test_system_shock_tubes_keep_order_and_exact_shock_particles(state):
    hl, vl, hr, vr = state
    system = IsothermalSystem()
    solver = SystemCPM.from_profile(system, lambda x: np.where(x < 0.5, hl, hr), lambda x: np.where(x < 0.5, vl, vr),
                                    x_left=0.0, x_right=1.0, count=11, jumps=(0.5,), add_spacing=0.1)
    solver.advance(0.1)
    _assert_ordered_and_entropic(solver)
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
        _assert_ordered_and_entropic(solver)


def _piecewise(values, cuts):
    return lambda x: np.select([x < c for c in cuts], values[:-1], values[-1])


def _run_against(exact, cuts, t_end, **options):
    """CPM (11 particles per family, jumps split exactly) against ``exact`` at three times up to ``t_end``:
    L1 to round-off, Rankine-Hugoniot and Lax at every shock particle, each family's particles ordered."""
    system = IsothermalSystem()
    h0 = _piecewise([s[0] for s in exact.states], cuts)
    v0 = _piecewise([s[1] for s in exact.states], cuts)
    solver = SystemCPM.from_profile(system, h0, v0, x_left=0.0, x_right=1.0, count=11, jumps=tuple(cuts),
                                    add_spacing=0.1, **options)
    for t in (0.5 * exact.event_time, exact.event_time, t_end):
        solver.advance(t)
        q = np.linspace(0.0, 1.0, 997)
        q = q[np.min(np.abs(q[:, None] - np.array([[*exact.shock_positions(t), 2.0]])), axis=1) > 1e-9]
        _assert_ordered_and_entropic(solver)
        h, v = solver.evaluate(q)
        he, ve = exact.sample(q, t)
        assert np.mean(np.abs(h - he) + np.abs(v - ve)) < 1e-10
    return solver


strengths = st.floats(0.05, 0.8)
bases = st.tuples(st.floats(-0.5, 0.5), st.floats(-0.3, 0.3))


@settings(max_examples=15, deadline=None)
@given(bases, strengths, strengths)
def test_head_on_collisions_match_the_exact_riemann_problem_of_the_outer_states(base, d_left, d_right):
    from partflow.exact import isothermal_shock_partner, shock_collision

    h0, v0 = base
    left = (h0 + d_left, isothermal_shock_partner(h0, v0, h0 + d_left, 1)[0])
    right = (h0 + d_right, isothermal_shock_partner(h0, v0, h0 + d_right, 0)[0])
    exact = shock_collision(left, base, right, 0.3, 0.7)
    solver = _run_against(exact, [0.3, 0.7], exact.event_time + 0.08)
    assert solver.stats.collisions == 1


@settings(max_examples=15, deadline=None)
@given(bases, strengths, strengths)
def test_overtaking_shocks_match_the_exact_riemann_problem_of_the_outer_states(base, d_ahead, d_behind):
    from hypothesis import assume

    from partflow.exact import isothermal_shock_partner, shock_collision

    h0, v0 = base
    middle = (h0 + d_ahead, isothermal_shock_partner(h0, v0, h0 + d_ahead, 1)[0])
    left = (middle[0] + d_behind, isothermal_shock_partner(*middle, middle[0] + d_behind, 1)[0])
    exact = shock_collision(left, middle, base, 0.1, 0.25)
    assume(exact.event_position < 0.8)
    _run_against(exact, [0.1, 0.25], exact.event_time + 0.05)


@settings(max_examples=15, deadline=None)
@given(st.floats(-0.5, 0.5), strengths)
def test_shocks_reflect_at_a_closed_end_as_in_the_mirrored_problem(h0, strength):
    from partflow.cpm.boundaries import closed_end
    from partflow.exact import isothermal_shock_partner, shock_reflection

    left = (h0 + strength, isothermal_shock_partner(h0, 0.0, h0 + strength, 1)[0])
    exact = shock_reflection(left, (h0, 0.0), 0.5, 1.0, velocity=0.0)
    solver = _run_against(exact, [0.5], exact.event_time + 0.1, right=closed_end())
    assert solver.stats.reflections == 1 and [s.family for s in solver.shocks] == [0]


@settings(max_examples=60, deadline=None)
@given(st.floats(-5.0, 50.0), st.floats(-5.0, 5.0), st.floats(-5.0, 50.0), st.floats(-5.0, 5.0))
def test_isothermal_riemann_sweep_from_split_jumps_is_exact_or_a_named_error(hl, vl, hr, vr):
    """Issue 16: any isothermal Riemann data with h in [-5, 50], v in [-5, 5] (h = log rho: every finite
    state is physical, there is no vacuum), split at x = 0.5 and run until the fastest wave has
    travelled 0.45 (no wave leaves [0, 1]): L1 (piecewise between all break points) < 1e-10, or a
    one-line PartflowError naming the case, never a wrong answer."""
    speed = float(np.max(np.abs(isothermal_riemann(hl, vl, hr, vr, 0.5).breakpoints(1.0) - 0.5)))
    t_end = min(0.25, 0.45 / max(speed, 1e-12))
    try:
        result = run_shock_tube("tube1", "cpm", 11, states=(hl, vl, hr, vr), t_end=t_end)
    except PartflowError as error:
        message = str(error)
        assert "\n" not in message and message.startswith(f"shock tube ({hl:.17g}, {vl:.17g} | ")
        return
    assert result.l1 < 1e-10
    assert result.extra["lax_margin"] > 0.0
