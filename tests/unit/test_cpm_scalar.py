"""Scalar CPM: exactness on the seed's Burgers and advection cases, and bad input."""

import math

import numpy as np
import pytest

from partflow.cpm import ScalarCPM, sample_particles
from partflow.errors import InvalidArgumentError, SimulationBlowUpError
from partflow.exact import burgers_linear_profile, burgers_riemann, burgers_sine
from partflow.systems.scalar import BURGERS, ScalarLaw, linear_advection


def _step(count=9):
    x, u, shocks = sample_particles(BURGERS, lambda x: np.where(x < -0.5, 1.0, 0.5), -1.0, 1.0, count,
                                    jumps=[-0.5])
    return ScalarCPM(BURGERS, x, u, x_left=-1.0, x_right=1.0, add_spacing=0.25, shocks=shocks, inflow_left=1.0)


def test_step_shock_moves_with_rankine_hugoniot_speed():
    solver = _step()
    solver.advance(0.5)
    (xs, ul, ur), = solver.shocks()
    assert xs == pytest.approx(-0.5 + 0.75 * 0.5, abs=1e-14)
    assert (ul, ur) == (1.0, 0.5)
    q = np.linspace(-1, 1, 101)
    assert np.max(np.abs(solver.evaluate(q) - burgers_riemann(q, 0.5, u_left=1, u_right=0.5, x0=-0.5))) == 0.0


def test_rarefaction_fan_is_exact_and_filled_by_additions():
    x, u, shocks = sample_particles(BURGERS, lambda x: np.where(x < 0, 0.0, 1.0), -1, 1, 11, jumps=[0.0])
    assert shocks == []
    solver = ScalarCPM(BURGERS, x, u, x_left=-1, x_right=1, add_spacing=0.1)
    solver.advance(0.5)
    q = np.linspace(-1, 1, 201)
    assert np.max(np.abs(solver.evaluate(q) - burgers_riemann(q, 0.5, u_left=0, u_right=1))) < 1e-14
    assert solver.stats.additions > 0
    assert np.max(np.diff(solver.positions)) <= 0.1 + 1e-12


def test_linear_profile_exact_before_focus():
    x, u, _ = sample_particles(BURGERS, lambda x: -x, -1, 1, 5)
    solver = ScalarCPM(BURGERS, x, u, x_left=-1, x_right=1, add_spacing=1.0)
    solver.advance(0.75)
    q = np.linspace(-0.25, 0.25, 11)
    assert np.allclose(solver.evaluate(q), burgers_linear_profile(q, 0.75), atol=1e-14)


def test_linear_advection_translates_periodically():
    law = linear_advection(1.0)
    x, u, _ = sample_particles(law, lambda x: np.sin(2 * math.pi * x), 0, 1, 16, periodic=True)
    solver = ScalarCPM(law, x, u, x_left=0, x_right=1, add_spacing=0.2, boundary="periodic")
    before = solver.evaluate(np.linspace(0, 1, 50))
    solver.advance(1.0)
    assert np.allclose(solver.evaluate(np.linspace(0, 1, 50)), before, atol=1e-12)


def test_sine_forms_one_stationary_shock_and_converges():
    errors = []
    for n in (64, 128):
        x, u, _ = sample_particles(BURGERS, lambda x: np.sin(2 * math.pi * x), 0, 1, n, periodic=True)
        solver = ScalarCPM(BURGERS, x, u, x_left=0, x_right=1, add_spacing=2 / n, boundary="periodic")
        solver.advance(0.3)
        (xs, ul, ur), = solver.shocks()
        assert abs(xs - 0.5) < 1e-5 and ul > ur
        q = (np.arange(4000) + 0.5) / 4000
        errors.append(np.mean(np.abs(solver.evaluate(q) - burgers_sine(q, 0.3))))
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_bad_input_gives_clear_errors():
    x = np.array([0.0, 0.5, 1.0])
    u = np.zeros(3)
    with pytest.raises(InvalidArgumentError, match="x_left"):
        ScalarCPM(BURGERS, x, u, x_left=1.0, x_right=1.0, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="values must be finite"):
        ScalarCPM(BURGERS, x, np.array([0.0, np.nan, 1.0]), x_left=0, x_right=1, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="positions must be finite"):
        ScalarCPM(BURGERS, np.array([0.0, np.inf]), np.zeros(2), x_left=0, x_right=1, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="at least 2"):
        ScalarCPM(BURGERS, x[:1], u[:1], x_left=0, x_right=1, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="sorted"):
        ScalarCPM(BURGERS, x[::-1], u, x_left=0, x_right=1, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="add_spacing"):
        ScalarCPM(BURGERS, x, u, x_left=0, x_right=1, add_spacing=0.0)
    with pytest.raises(InvalidArgumentError, match="Lax"):
        ScalarCPM(BURGERS, x, u, x_left=0, x_right=1, add_spacing=0.1, shocks=[(0.25, 0.0, 1.0)])
    with pytest.raises(InvalidArgumentError, match="law"):
        ScalarLaw("euler")
    with pytest.raises(InvalidArgumentError, match="count"):
        sample_particles(BURGERS, lambda x: x, 0, 1, 1)
    with pytest.raises(InvalidArgumentError, match="x_left"):
        sample_particles(BURGERS, lambda x: x, 1, 0, 5)
    with pytest.raises(InvalidArgumentError, match="u0"):
        sample_particles(BURGERS, lambda x: np.full_like(x, np.nan), 0, 1, 5)
    solver = ScalarCPM(BURGERS, x, u, x_left=0, x_right=1, add_spacing=0.1)
    with pytest.raises(InvalidArgumentError, match="t_end"):
        solver.advance(-1.0)


def test_seam_collision_and_step_limit_raise_blow_up_errors():
    x, u, _ = sample_particles(BURGERS, lambda x: -np.sin(2 * math.pi * x), 0, 1, 32, periodic=True)
    solver = ScalarCPM(BURGERS, x, u, x_left=0, x_right=1, add_spacing=1 / 16, boundary="periodic")
    with pytest.raises(SimulationBlowUpError, match="seam") as info:
        solver.advance(0.5)
    assert info.value.time < 0.5
    solver = _step()
    with pytest.raises(SimulationBlowUpError, match="max_steps"):
        solver.advance(0.5, max_steps=2)
