"""System CPM: shock tubes and valve closure against exact solutions; shock particles; bad input."""

import numpy as np
import pytest

from partflow.cases.cpm_systems import run_shock_tube
from partflow.cases.cpm_water_hammer import head_rise_and_period, run_valve
from partflow.cpm.boundaries import FreeBoundary, constant_head, periodic_head, valve_closure
from partflow.cpm.system_cpm import SystemCPM
from partflow.errors import InvalidArgumentError
from partflow.systems.characteristic import (
    IsothermalSystem,
    LinearAcousticSystem,
    rankine_hugoniot_residual,
    satisfies_lax,
    solve_shock,
)

SYSTEM = IsothermalSystem()


@pytest.mark.parametrize("tube", ["tube1", "tube2", "tube3"])
def test_shock_tubes_match_the_exact_riemann_solution(tube):
    result = run_shock_tube(tube, "cpm", 11, samples=2000)
    assert result.l1 < 1e-6
    for xs, xe in zip(sorted(result.shock_positions), sorted(result.exact_shock_positions), strict=True):
        assert abs(xs - xe) < 1e-6


def test_shock_particles_satisfy_rankine_hugoniot_and_lax():
    solver = SystemCPM.from_profile(SYSTEM, lambda x: np.where(x < 0.5, 1.0, 1.0),
                                    lambda x: np.where(x < 0.5, 0.0, -1.0), x_left=0, x_right=1, count=11,
                                    jumps=(0.5,), add_spacing=0.1)
    solver.advance(0.2)
    assert {s.family for s in solver.shocks} == {0, 1}
    for s in solver.shocks:
        residual = rankine_hugoniot_residual(SYSTEM, s.w_left[:, None], s.w_right[:, None], s.sigma)
        assert np.max(np.abs(residual)) < 1e-13
        assert satisfies_lax(SYSTEM, s.family, s.w_left, s.w_right, s.sigma)


def test_solve_shock_recovers_a_known_two_shock():
    # 2-shock from (h*, v*) to R = (0, 0): v* - vR = 2 sinh(h*/2), sigma = vR + exp(h*/2)
    h_star = 0.4
    v_star = 2 * np.sinh(0.2)
    wl = SYSTEM.invariants(np.array([h_star]), np.array([v_star]))[:, 0]
    wr = SYSTEM.invariants(np.array([0.0]), np.array([0.0]))[:, 0]
    guess_left = wl.copy()
    guess_left[0] += 0.05  # outgoing w- unknown: start away from the answer
    left, right, sigma = solve_shock(SYSTEM, 1, guess_left, wr, 1.0)
    assert np.allclose(left, wl, atol=1e-13)
    assert sigma == pytest.approx(np.exp(0.2), abs=1e-13)


def test_linear_sudden_closure_is_exact_with_sharp_fronts():
    result = run_valve("cpm", 11, v0=1e-3, t_end=8.5, sample_interval=0.01)
    assert result.extra["max_error"] < 1e-10
    rise, period = head_rise_and_period(result.x, result.solution[0], 1e-3, 0.1)
    assert rise == pytest.approx(1.0, abs=1e-10)
    assert period == pytest.approx(4.0, abs=1e-9)


def test_friction_relaxes_invariants_as_in_the_seed():
    system = LinearAcousticSystem(friction=2.0)
    w = np.array([[0.0], [1.0]])
    assert system.relax(1, w[1], w, 0.5)[0] == pytest.approx(np.exp(-0.5))


def test_mass_and_momentum_of_a_uniform_state():
    solver = SystemCPM.from_profile(SYSTEM, lambda x: 0.5 + 0 * x, lambda x: 0.25 + 0 * x, x_left=0, x_right=2,
                                    count=5, add_spacing=0.5)
    mass, momentum = solver.integrals()
    assert mass == pytest.approx(2 * np.exp(0.5), rel=1e-14)
    assert momentum == pytest.approx(0.5 * np.exp(0.5), rel=1e-14)


def test_bad_input_gives_clear_errors():
    zero = lambda x: 0 * x  # noqa: E731
    with pytest.raises(InvalidArgumentError, match="closure_time"):
        valve_closure(1e-3, 0.1, -1.0)
    with pytest.raises(InvalidArgumentError, match="t0"):
        valve_closure(1e-3, -0.1)
    with pytest.raises(InvalidArgumentError, match="x_left"):
        SystemCPM.from_profile(SYSTEM, zero, zero, x_left=1, x_right=0, count=5, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="count"):
        SystemCPM.from_profile(SYSTEM, zero, zero, x_left=0, x_right=1, count=1, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="finite"):
        SystemCPM.from_profile(SYSTEM, lambda x: np.full_like(x, np.inf), zero, x_left=0, x_right=1, count=5,
                               add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="at least 2"):
        SystemCPM(SYSTEM, [np.array([0.0]), np.array([0.0, 1.0])], [np.zeros(1), np.zeros(2)], [], x_left=0,
                  x_right=1, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="boundary condition"):
        SystemCPM.from_profile(SYSTEM, zero, zero, x_left=0, x_right=1, count=5, add_spacing=0.1, left="wall")
    with pytest.raises(InvalidArgumentError, match="friction"):
        IsothermalSystem(friction=-1.0)
    with pytest.raises(InvalidArgumentError, match="v0"):
        run_valve("cpm", 11, v0=0.0)
    with pytest.raises(InvalidArgumentError, match="omega"):
        periodic_head(0.0, 0.1, -1.0)
    assert isinstance(SystemCPM.from_profile(SYSTEM, zero, zero, x_left=0, x_right=1, count=3,
                                             add_spacing=0.5, left=constant_head(0.0)).right, FreeBoundary)


def test_ramp_start_shock_agrees_with_a_fine_solution_of_the_same_data():
    """From a ramp the exact solution is not the Riemann solution (its shock is displaced by O(ramp width));
    against a fine Van Leer solution of the same ramp data CPM's shock is within the issue's 1e-3."""
    from partflow.cases.cpm_scalar import fv_shock_positions

    width = 1.0 / 40
    cpm = run_shock_tube("tube1", "cpm", 41, ramp=True, samples=1000)
    reference = run_shock_tube("tube1", "vanleer", 1000, ramp_width=width)
    (x_cpm,) = cpm.shock_positions
    (x_ref,) = fv_shock_positions(reference.x, reference.solution[0], [x_cpm])
    assert abs(x_cpm - x_ref) < 1e-3
    assert abs(x_ref - cpm.exact_shock_positions[0]) > 2e-3  # the data's own offset from the Riemann shock


def test_a_particle_crossing_a_shock_follows_its_broken_characteristic():
    """A w- particle that meets a 2-shock inside a step moves on at the speed of the state behind it."""
    h_star = 0.4
    v_star = 2 * np.sinh(0.2)  # the 2-shock (h*, v*) | (0, 0) of speed e^{0.2}
    solver = SystemCPM.from_profile(SYSTEM, lambda x: np.where(x < 0.5, h_star, 0.0),
                                    lambda x: np.where(x < 0.5, v_star, 0.0), x_left=0, x_right=1, count=11,
                                    jumps=(0.5,), add_spacing=0.1)
    x0 = 0.6  # the w- particle ahead of the shock moves at -1
    dt = 0.06
    solver._step(dt)
    meet = 0.1 / (1.0 + np.exp(0.2))
    expected = 0.5 + np.exp(0.2) * meet + (v_star - 1.0) * (dt - meet)
    assert np.min(np.abs(solver.x[0] - expected)) < 1e-13
    heun = x0 + 0.5 * dt * (-1.0 + v_star - 1.0)  # the average of the speeds on both sides
    assert abs(heun - expected) > 1e-3


def test_merging_keeps_the_edge_of_a_fan_in_place():
    """Of two close particles with equal values the one in the constant stretch is removed, not the edge."""
    solver = SystemCPM.from_profile(SYSTEM, lambda x: 0.0 * x, lambda x: 0.0 * x, x_left=0, x_right=1, count=11,
                                    add_spacing=0.1)
    x0, w0 = solver.x[0].copy(), solver.w[0].copy()
    solver.x[0] = np.sort(np.append(x0, 0.505))  # a particle 0.005 from the one at 0.5
    solver.w[0] = np.append(w0, 0.0)
    solver.w[0][solver.x[0] > 0.505] = 0.1 * (solver.x[0][solver.x[0] > 0.505] - 0.505)  # a kink at 0.505
    before = solver.evaluate(np.linspace(0, 1, 101))
    solver._manage()
    assert solver.stats.merges == 1 and 0.505 in solver.x[0] and 0.5 not in solver.x[0]
    assert np.allclose(solver.evaluate(np.linspace(0, 1, 101))[0], before[0], atol=1e-15)
