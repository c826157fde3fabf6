"""Shock-shock and shock-wall interactions of the system CPM (front tracking) against exact solutions;
the Riemann waves of the system layer; bad input."""

import math

import numpy as np
import pytest

from partflow.cases.cpm_interactions import INTERACTION_CASES, run_interaction
from partflow.cpm import SystemCPM, boundary_wave, closed_end, make_wave, riemann_waves
from partflow.errors import InvalidArgumentError
from partflow.exact import isothermal_riemann, isothermal_shock_partner, shock_collision, shock_reflection
from partflow.systems.characteristic import (
    IsothermalSystem,
    LinearAcousticSystem,
    rankine_hugoniot_residual,
    satisfies_lax,
)

SYSTEM = IsothermalSystem()


def _w(h, v):
    return SYSTEM.invariants(np.array([h]), np.array([v]))[:, 0]


def _assert_shocks_exact_and_entropic(solver):
    for s in solver.shocks:
        residual = rankine_hugoniot_residual(solver.system, s.w_left[:, None], s.w_right[:, None], s.sigma)
        assert np.max(np.abs(residual)) < 1e-13
        assert satisfies_lax(solver.system, s.family, s.w_left, s.w_right, s.sigma)
    for x in solver.x:
        assert np.all(np.diff(x) >= 0.0)
    assert all(a.x <= b.x for a, b in zip(solver.shocks, solver.shocks[1:], strict=False))


@pytest.mark.parametrize("name", list(INTERACTION_CASES))
@pytest.mark.parametrize("size", [11, 21])
def test_interactions_are_exact_to_round_off(name, size):
    result = run_interaction(name, "cpm", size, samples=4000)
    assert result.l1 < 1e-12
    assert result.extra["event_time_error"] < 1e-12 and result.extra["event_position_error"] < 1e-12
    assert result.extra["collisions"] + result.extra["reflections"] == 1
    for found, expected in zip(result.shock_positions, result.exact_shock_positions, strict=True):
        assert abs(found - expected) < 1e-12
    if result.shock_positions:
        assert result.extra["state_error"] < 1e-12 and result.extra["speed_error"] < 1e-12


def test_collision_leaves_entropic_rankine_hugoniot_shocks_in_order():
    case = INTERACTION_CASES["collision"]
    exact = case.exact
    solver = SystemCPM.from_profile(SYSTEM, lambda x: np.select([x < 0.25, x < 0.75], [0.5, 0.0], 0.3),
                                    lambda x: np.select([x < 0.25, x < 0.75], [exact.states[0][1], 0.0],
                                                        exact.states[2][1]),
                                    x_left=0, x_right=1, count=16, jumps=(0.25, 0.75), add_spacing=1 / 15)
    for t in (0.1, exact.event_time, 0.25, 0.35):
        solver.advance(t)
        _assert_shocks_exact_and_entropic(solver)
    assert [s.family for s in solver.shocks] == [0, 1]
    assert solver.events[0][0] == "collision"
    assert solver.events[0][1] == pytest.approx(exact.event_time, abs=1e-13)


def test_closed_end_reflection_matches_the_mirrored_riemann_problem():
    h_left = 0.4
    v_left = isothermal_shock_partner(0.0, 0.0, h_left, 1)[0]
    solver = SystemCPM.from_profile(SYSTEM, lambda x: np.where(x < 0.6, h_left, 0.0),
                                    lambda x: np.where(x < 0.6, v_left, 0.0), x_left=0, x_right=1, count=11,
                                    jumps=(0.6,), add_spacing=0.1, right=closed_end())
    solver.advance(0.6)
    _assert_shocks_exact_and_entropic(solver)
    mirrored = isothermal_riemann(h_left, v_left, h_left, -v_left)
    (shock,) = solver.shocks
    h_wall, v_wall = SYSTEM.primitive(shock.w_right[:, None])
    assert h_wall[0] == pytest.approx(mirrored.h_star, abs=1e-13) and abs(v_wall[0]) < 1e-13
    assert shock.sigma == pytest.approx(mirrored.shock_speeds[0], abs=1e-13)
    h_end, v_end = solver.evaluate(np.array([1.0]))
    assert h_end[0] == pytest.approx(mirrored.h_star, abs=1e-13) and abs(v_end[0]) < 1e-13


def test_riemann_waves_follow_the_exact_wave_kinds():
    for states in ((2, 0, 1, 0), (1, 0, 1, -1), (1, -1, 1, 0)):
        waves = riemann_waves(SYSTEM, _w(*states[:2]), _w(*states[2:]))
        kinds = tuple("shock" if w.is_shock else "rarefaction" for w in waves)
        assert kinds == isothermal_riemann(*states).wave_kinds
    assert riemann_waves(SYSTEM, _w(0.3, 0.1), _w(0.3, 0.1)) == []


def test_boundary_wave_of_the_linear_system_is_the_characteristic_condition():
    system = LinearAcousticSystem()
    inside = np.array([0.2, 0.5])  # w-, w+
    wall, wave = boundary_wave(system, inside, at_left=False, velocity=0.1)
    assert wall[1] == pytest.approx(inside[1], abs=1e-15) and wall[0] == pytest.approx(inside[1] - 0.1)
    assert wave.family == 0 and not wave.is_shock  # linearly degenerate: a coincident pair
    wall, wave = boundary_wave(system, inside, at_left=True, head=1.0)
    assert wall[0] == pytest.approx(inside[0], abs=1e-15) and wall[1] == pytest.approx(1.0 - inside[0])
    assert wave.family == 1
    assert boundary_wave(system, inside, at_left=True, head=0.7)[1] is None


def test_reservoir_reflection_is_a_rarefaction_pair_on_the_wave_curve():
    inside = _w(0.4, isothermal_shock_partner(0.0, 0.0, 0.4, 1)[0])
    wall, wave = boundary_wave(SYSTEM, inside, at_left=False, head=0.0)
    assert not wave.is_shock and wave.family == 0
    assert wall[1] == pytest.approx(inside[1], abs=1e-14)  # w+ is constant across a 1-rarefaction
    assert SYSTEM.primitive(wall[:, None])[0][0] == pytest.approx(0.0, abs=1e-14)


def test_bad_interaction_input_gives_clear_errors():
    middle = (0.3, isothermal_shock_partner(0.0, 0.0, 0.3, 0)[0])  # behind a 1-shock into (0, 0)
    right = (0.0, middle[1] - 2 * math.sinh(0.15))  # ahead of a 2-shock from the middle state
    with pytest.raises(InvalidArgumentError, match="do not meet"):
        shock_collision((0.0, 0.0), middle, right, 0.2, 0.4)
    with pytest.raises(InvalidArgumentError, match="single shock"):
        shock_collision((1.0, 0.0), (0.0, 0.0), (0.3, 0.0), 0.2, 0.4)
    left = (0.4, isothermal_shock_partner(0, 0, 0.4, 1)[0])
    with pytest.raises(InvalidArgumentError, match="wall condition"):
        shock_reflection(left, (0.0, 0.0), 0.5, 1.0, velocity=0.2)
    with pytest.raises(InvalidArgumentError, match="x_wall"):
        shock_reflection(left, (0.0, 0.0), 0.5, 0.4, velocity=0.0)
    with pytest.raises(InvalidArgumentError, match="family"):
        make_wave(SYSTEM, 2, _w(0, 0), _w(1, 0))
    with pytest.raises(InvalidArgumentError, match="w_left"):
        riemann_waves(SYSTEM, np.zeros(3), _w(1, 0))
    with pytest.raises(InvalidArgumentError, match="case"):
        run_interaction("bounce", "cpm", 11)
    assert math.isfinite(INTERACTION_CASES["collision"].exact.event_time)
