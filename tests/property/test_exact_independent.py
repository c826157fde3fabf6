"""The exact solutions against second implementations built differently (:mod:`partflow.exact.independent`),
over wide data ranges, and Rankine-Hugoniot and Lax residuals of every shock each returns.

Tolerances come from round-off: both isothermal solvers deliver the middle state to a few ulps of the
data (``TOL = 64 eps (1 + |h_L| + |v_L| + |h_R| + |v_R|)``: the curves have slopes of order 1); the
mass-balance speed ``v + [v] e^d/expm1(d)`` of the second solver loses ``TOL/|d|`` for a weak shock of
head jump ``d`` (its conditioning), so speeds are compared to ``TOL (1 + 1/|d|)``. The Rankine-Hugoniot
residual is written here from the conserved variables ``U = (e^h, e^h v)``,
``F = (e^h v, e^h (v^2 + 1))``, relative to the size of its terms."""

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from partflow.exact import burgers_riemann, burgers_sine, isothermal_riemann, linear_water_hammer
from partflow.exact.independent import (
    burgers_riemann_by_hopf_lax,
    burgers_sine_by_hopf_lax,
    isothermal_riemann_by_velocity,
    linear_water_hammer_by_marching,
    sudden_closure_valve_head,
)

EPS = np.finfo(float).eps
heads = st.floats(-5.0, 50.0)
velocities = st.floats(-5.0, 5.0)


def _tolerance(*state):
    return 64 * EPS * (1.0 + sum(abs(s) for s in state))


def _relative_rh_residual(left, right, sigma):
    def u_f(h, v):
        rho = math.exp(h)
        return np.array([rho, rho * v]), np.array([rho * v, rho * (v * v + 1.0)])

    (ul, fl), (ur, fr) = u_f(*left), u_f(*right)
    scale = abs(sigma) * (np.abs(ul) + np.abs(ur)) + np.abs(fl) + np.abs(fr)
    return float(np.max(np.abs(sigma * (ul - ur) - (fl - fr)) / scale))


def _check_shocks(left, right, star, kinds, speeds, tol):
    """RH to round-off and strict Lax for every shock of one solver's answer."""
    for family, (a, b) in enumerate(((left, star), (star, right))):
        if kinds[family] != "shock":
            continue
        sigma = speeds[family]
        assert _relative_rh_residual(a, b, sigma) < tol * (1.0 + 1.0 / max(abs(a[0] - b[0]), 1e-300))
        offset = -1.0 if family == 0 else 1.0
        # sigma comes from flux and state differences of size |d|, so it carries an error of about
        # tol / |d|, while the Lax margin of a shock of strength |d| is about |d| / 2: Lax is asserted
        # strictly where the margin exceeds twice that error, and up to that error below.
        strength = abs(a[0] - b[0])
        slack = tol * (1.0 + 1.0 / max(strength, 1e-300))
        if strength > 4.0 * slack:
            assert a[1] + offset > sigma > b[1] + offset
        else:
            assert a[1] + offset + slack >= sigma >= b[1] + offset - slack


@settings(max_examples=400, deadline=None)
@given(heads, velocities, heads, velocities)
def test_isothermal_solvers_agree_and_their_shocks_satisfy_rankine_hugoniot_and_lax(hl, vl, hr, vr):
    first = isothermal_riemann(hl, vl, hr, vr)
    second = isothermal_riemann_by_velocity(hl, vl, hr, vr)
    tol = _tolerance(hl, vl, hr, vr)
    assert abs(first.h_star - second["h_star"]) <= tol
    assert abs(first.v_star - second["v_star"]) <= tol
    left, right = (hl, vl), (hr, vr)
    for family, ahead in enumerate((hl, hr)):
        d = first.h_star - ahead
        if abs(d) > tol:  # away from the tie between a weak shock and a weak fan
            assert first.wave_kinds[family] == second["kinds"][family]
            if first.wave_kinds[family] == "shock":
                assert abs(first.shock_speeds[family] - second["speeds"][family]) <= tol * (1.0 + 1.0 / abs(d))
    _check_shocks(left, right, (first.h_star, first.v_star), first.wave_kinds, first.shock_speeds, tol)
    _check_shocks(left, right, (second["h_star"], second["v_star"]), second["kinds"], second["speeds"], tol)


@settings(max_examples=100, deadline=None)
@given(heads, velocities, heads, velocities)
def test_isothermal_closed_forms(hl, vl, hr, vr):
    """Two fans: h + v and h - v are carried across them, so h_* = (h_L + v_L + h_R - v_R)/2. A symmetric
    collision (h, v | h, -v), v > 0: v_* = 0 and h_* = h + 2 asinh(v/2)."""
    solution = isothermal_riemann(hl, vl, hr, vr)
    if solution.wave_kinds == ("rarefaction", "rarefaction"):
        assert abs(solution.h_star - 0.5 * (hl + vl + hr - vr)) <= _tolerance(hl, vl, hr, vr)
    assume(vl > 0.0)
    symmetric = isothermal_riemann(hl, vl, hl, -vl)
    assert abs(symmetric.v_star) <= _tolerance(hl, vl)
    assert abs(symmetric.h_star - (hl + 2.0 * math.asinh(0.5 * vl))) <= _tolerance(hl, vl)


def _cosine_valve(v0, t0, tc):
    def velocity(t):
        s = np.clip((np.asarray(t, dtype=float) - t0) / tc, 0.0, 1.0)
        return v0 * 0.5 * (1.0 + np.cos(math.pi * s))
    return velocity


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(1e-4, 1.0), st.floats(0.0, 2.0), st.floats(0.1, 5.0),
       st.integers(1, 300), st.sampled_from([11, 21, 41]))
def test_water_hammer_tracing_agrees_with_marching_characteristics(h0, v0, t0, tc, steps, nodes):
    """Continuous (cosine) valve laws, so that no front sits on a node; the marching is exact at the nodes."""
    valve = _cosine_valve(v0, t0, tc)
    t = steps / (nodes - 1)
    x, h, v = linear_water_hammer_by_marching(nodes, t, h_reservoir=h0, v_initial=v0,
                                              valve_velocity=lambda s: float(valve(s)))
    he, ve = linear_water_hammer(x, t, h_reservoir=h0, v_initial=v0, valve_velocity=valve)
    scale = 64 * EPS * (abs(h0) + v0) * (1.0 + t)
    assert np.max(np.abs(h - he)) <= scale and np.max(np.abs(v - ve)) <= scale


@settings(max_examples=40, deadline=None)
@given(st.floats(1e-4, 1.0), st.floats(0.0, 1.0), st.lists(st.floats(0.0, 12.0), min_size=1, max_size=20))
def test_water_hammer_sudden_closure_is_the_joukowsky_square_wave(v0, t0, times):
    t = np.array([s for s in times if min(abs(np.mod(s - t0, 2.0)), abs(np.mod(s - t0, 2.0) - 2.0)) > 1e-9])
    assume(t.size > 0)
    for ti, expected in zip(t, sudden_closure_valve_head(t, v_initial=v0, t_close=t0), strict=True):
        h, _ = linear_water_hammer(np.array([1.0]), float(ti), h_reservoir=0.0, v_initial=v0,
                                   valve_velocity=lambda s: np.where(s < t0, v0, 0.0))
        assert abs(h[0] - expected) <= 64 * EPS * v0


@settings(max_examples=200, deadline=None)
@given(st.floats(-5.0, 5.0), st.floats(-5.0, 5.0), st.floats(-1.0, 1.0), st.floats(1e-3, 2.0),
       st.lists(st.floats(-12.0, 12.0), min_size=1, max_size=20))
def test_burgers_riemann_agrees_with_hopf_lax(ul, ur, x0, t, points):
    x = np.array(points)
    if ul > ur:  # keep away from the shock, where either side is right
        x = x[np.abs(x - x0 - 0.5 * (ul + ur) * t) > 1e-9 * (1.0 + abs(x0))]
    assume(x.size > 0)
    first = burgers_riemann(x, t, u_left=ul, u_right=ur, x0=x0)
    second = burgers_riemann_by_hopf_lax(x, t, u_left=ul, u_right=ur, x0=x0)
    assert np.max(np.abs(first - second)) <= 64 * EPS * (1.0 + abs(ul) + abs(ur) + (np.abs(x).max() + abs(x0)) / t)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.01, 0.6), st.lists(st.floats(0.0, 1.0), min_size=1, max_size=10))
def test_burgers_sine_agrees_with_hopf_lax(t, points):
    x = np.array(points)
    x = x[(np.abs(x - 0.5) > 1e-3) & (x > 1e-3) & (x < 1.0 - 1e-3)]
    assume(x.size > 0)
    assert np.max(np.abs(burgers_sine(x, t) - burgers_sine_by_hopf_lax(x, t))) <= 1e-13
