"""Exact Burgers, isothermal Riemann and linear water-hammer solutions."""

import math

import numpy as np
import pytest

from partflow.errors import InvalidArgumentError
from partflow.exact import (
    burgers_linear_profile,
    burgers_riemann,
    burgers_sine,
    burgers_sine_shock_time,
    isothermal_boundary_state,
    isothermal_riemann,
    isothermal_shock_partner,
    linear_water_hammer,
    shock_collision,
    shock_reflection,
)
from partflow.systems.characteristic import IsothermalSystem, rankine_hugoniot_residual


def test_burgers_riemann_shock_and_fan():
    x = np.array([-0.2, 0.1, 0.3])
    assert list(burgers_riemann(x, 0.4, u_left=1.0, u_right=0.0)) == [1.0, 1.0, 0.0]  # shock at 0.2
    assert np.allclose(burgers_riemann(x, 0.5, u_left=0.0, u_right=1.0), [0.0, 0.2, 0.6])


def test_burgers_linear_profile_and_focus():
    assert burgers_linear_profile(np.array([0.5]), 0.5)[0] == pytest.approx(-1.0)
    with pytest.raises(InvalidArgumentError, match="focus"):
        burgers_linear_profile(np.array([0.5]), 1.0)


def test_burgers_sine_satisfies_characteristics_and_symmetry():
    t = 0.1  # before breaking
    x = np.linspace(0.01, 0.99, 37)
    u = burgers_sine(x, t)
    assert np.allclose(np.sin(2 * math.pi * (x - u * t)), u, atol=1e-13)
    t = 0.4  # after breaking: odd symmetry about x = 1/2 and a jump there
    u = burgers_sine(np.array([0.5 - 1e-9, 0.5 + 1e-9, 0.2, 0.8]), t)
    assert u[0] > 0.5 and u[1] == pytest.approx(-u[0]) and u[3] == pytest.approx(-u[2])
    assert burgers_sine_shock_time() == pytest.approx(1 / (2 * math.pi))


@pytest.mark.parametrize("states,kinds", [((2, 0, 1, 0), ("rarefaction", "shock")),
                                          ((1, 0, 1, -1), ("shock", "shock")),
                                          ((1, -1, 1, 0), ("rarefaction", "rarefaction"))])
def test_isothermal_riemann_wave_kinds_and_rankine_hugoniot(states, kinds):
    sol = isothermal_riemann(*states)
    assert sol.wave_kinds == kinds
    system = IsothermalSystem()
    star = system.invariants(np.array([sol.h_star]), np.array([sol.v_star]))
    left = system.invariants(np.array([states[0]]), np.array([states[1]]))
    right = system.invariants(np.array([states[2]]), np.array([states[3]]))
    s1, s2 = sol.shock_speeds
    if s1 is not None:
        assert np.max(np.abs(rankine_hugoniot_residual(system, left, star, s1))) < 1e-13
    else:  # w+ constant across a 1-rarefaction
        assert star[1, 0] == pytest.approx(left[1, 0], abs=1e-13)
    if s2 is not None:
        assert np.max(np.abs(rankine_hugoniot_residual(system, star, right, s2))) < 1e-13
    else:
        assert star[0, 0] == pytest.approx(right[0, 0], abs=1e-13)


def test_isothermal_fan_is_continuous():
    sol = isothermal_riemann(2.0, 0.0, 1.0, 0.0)
    x = np.linspace(-0.99, 0.99, 2001)
    h, _ = sol.sample(x, 1.0)
    inside = x < 1.0  # left of the 2-shock
    assert np.max(np.abs(np.diff(h[inside]))) < 1e-2


def test_isothermal_rejects_non_finite_states():
    with pytest.raises(InvalidArgumentError, match="h_left"):
        isothermal_riemann(np.nan, 0, 1, 0)


def test_water_hammer_square_wave():
    v0 = 1e-3

    def closed(tb):
        return np.where(tb < 0.1, v0, 0.0)

    for t, expected in ((1.0, v0), (3.0, -v0), (5.0, v0)):
        h, v = linear_water_hammer(np.array([1.0]), t, h_reservoir=0.0, v_initial=v0, valve_velocity=closed)
        assert h[0] == pytest.approx(expected, abs=1e-18)
        assert v[0] == pytest.approx(0.0, abs=1e-18)
    h, v = linear_water_hammer(np.array([0.0]), 1.5, h_reservoir=0.0, v_initial=v0, valve_velocity=closed)
    assert h[0] == 0.0 and v[0] == pytest.approx(-v0)


def _w(h, v):
    return IsothermalSystem().invariants(np.array([h]), np.array([v]))


@pytest.mark.parametrize("family", [0, 1])
def test_isothermal_shock_partner_satisfies_rankine_hugoniot_and_lax(family):
    ahead = (0.2, -0.3)
    v_behind, speed = isothermal_shock_partner(*ahead, 0.9, family)
    behind = (0.9, v_behind)
    left, right = (ahead, behind) if family == 0 else (behind, ahead)
    residual = rankine_hugoniot_residual(IsothermalSystem(), _w(*left), _w(*right), speed)
    assert np.max(np.abs(residual)) < 1e-13
    lam = lambda s: s[1] + (1.0 if family else -1.0)  # noqa: E731
    assert lam(left) > speed > lam(right)
    with pytest.raises(InvalidArgumentError, match="h_behind"):
        isothermal_shock_partner(*ahead, 0.1, family)


def test_boundary_state_closed_end_is_the_mirrored_riemann_problem():
    for h, v in ((0.4, 0.3), (-0.2, -0.5), (1.0, 0.0)):
        mirrored = isothermal_riemann(h, v, h, -v)
        right = isothermal_boundary_state(h, v, side="right", velocity=0.0)
        left = isothermal_boundary_state(h, -v, side="left", velocity=0.0)
        assert right == pytest.approx((mirrored.h_star, 0.0), abs=1e-13)
        assert left == pytest.approx((mirrored.h_star, 0.0), abs=1e-13)


def test_boundary_state_reservoir_lies_on_the_entering_wave_curve():
    h_wall, v_wall = isothermal_boundary_state(0.4, 0.2, side="right", head=0.1)
    solution = isothermal_riemann(0.4, 0.2, h_wall, v_wall)  # one 1-wave, no 2-wave
    assert h_wall == 0.1 and solution.h_star == pytest.approx(0.1, abs=1e-13)
    assert solution.v_star == pytest.approx(v_wall, abs=1e-13)
    with pytest.raises(InvalidArgumentError, match="supersonic"):
        isothermal_boundary_state(0.0, 1.5, side="right", head=0.0)
    with pytest.raises(InvalidArgumentError, match="exactly one"):
        isothermal_boundary_state(0.0, 0.0, side="left", head=0.0, velocity=0.0)
    with pytest.raises(InvalidArgumentError, match="side"):
        isothermal_boundary_state(0.0, 0.0, side="top", head=0.0)


def test_shock_collision_and_reflection_are_continuous_in_time_at_the_event():
    left = (0.5, isothermal_shock_partner(0.0, 0.0, 0.5, 1)[0])
    right = (0.3, isothermal_shock_partner(0.0, 0.0, 0.3, 0)[0])
    collision = shock_collision(left, (0.0, 0.0), right, 0.25, 0.75)
    te = collision.event_time
    assert collision.shock_positions(te) == pytest.approx([collision.event_position] * 2, abs=1e-15)
    x = np.linspace(0.0, 1.0, 101)
    x = x[np.abs(x - collision.event_position) > 0.02]
    before, after = collision.sample(x, te - 1e-9), collision.sample(x, te + 1e-9)
    assert np.allclose(before, after, atol=1e-12)
    reflection = shock_reflection(left, (0.0, 0.0), 0.6, 1.0, velocity=0.0)
    assert reflection.shock_positions(reflection.event_time + 0.1)[0] < 1.0
    h, v = reflection.sample(np.array([0.9999]), reflection.event_time + 1e-3)  # behind the reflected shock
    assert abs(v[0]) < 1e-13 and h[0] == pytest.approx(isothermal_riemann(*left, left[0], -left[1]).h_star)
