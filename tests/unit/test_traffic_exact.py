"""Exact LWR solutions (partflow.exact.traffic) against independent closed forms, ODEs and conservation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq

from partflow.errors import InvalidArgumentError
from partflow.exact.traffic import QueueRelease, RedLight, SineTraffic
from partflow.systems.traffic import GreenshieldsLaw

SINE = SineTraffic()


def test_sine_breaking_time_from_the_steepest_characteristic_slope():
    x0 = np.linspace(0.0, 1.0, 200_001)
    speed = GreenshieldsLaw().characteristic_speed(SINE.initial(x0))
    slope = np.gradient(speed, x0)
    t_b, x_b = SINE.breaking()
    assert t_b == pytest.approx(-1.0 / slope.min(), rel=1e-6)
    assert x_b == pytest.approx(1.0 / (2.0 * math.pi), rel=1e-12)


def test_sine_before_breaking_is_constant_along_characteristics():
    t = 0.12
    x0 = np.linspace(0.05, 0.95, 37)
    rho0 = np.sin(math.pi * x0)
    x = x0 + (1.0 - 2.0 * rho0) * t
    np.testing.assert_allclose(SINE.density(x, t), rho0, atol=1e-13)
    assert np.all(SINE.density(np.array([0.5 * t]), t) == 0.0)  # the empty road entering at x_L


def test_sine_shock_matches_an_ode_of_its_rankine_hugoniot_speed():
    t_b, x_b = SINE.breaking()

    def speed(t, s):
        if t <= t_b:
            return [1.0]
        # the right state: the foot y on the branch where y + (1 - 2 sin(pi y)) t increases (y >= c)
        fold = math.acos(t_b / t) / math.pi
        foot = brentq(lambda y: y + (1.0 - 2.0 * math.sin(math.pi * y)) * t - s[0], fold, 1.0, xtol=1e-15)
        return [1.0 - math.sin(math.pi * foot)]  # u_max (1 - (rho_L + rho_R)/rho_max) with rho_L = 0

    solution = solve_ivp(speed, [t_b, 0.5], [x_b], rtol=1e-11, atol=1e-13, method="DOP853")
    assert SINE.shock_position(0.5) == pytest.approx(solution.y[0, -1], abs=1e-9)
    assert math.isnan(SINE.shock_position(0.5 * t_b))


@pytest.mark.parametrize("t", [0.1, 0.3, 0.5])
def test_sine_vehicles_equal_the_integral_of_the_density(t):
    breaks = [SINE.shock_position(t)] if t > SINE.breaking()[0] else [t]
    total = sum(quad(lambda x: SINE.density(np.array([x]), t)[0], a, b, limit=200, epsabs=1e-12)[0]
                for a, b in zip([0.0, *breaks], [*breaks, 1.0], strict=True))
    assert SINE.vehicles(t) == pytest.approx(total, abs=1e-9)
    assert SINE.vehicles(0.0) == pytest.approx(2.0 / math.pi, rel=1e-14)


def test_queue_release_fan_tail_and_clearing_time():
    light = QueueRelease(queue_length=1.0)
    x = np.linspace(-0.4, 0.4, 9)
    np.testing.assert_allclose(light.density(x, 0.5), 0.5 * (1.0 - x / 0.5))
    assert light.tail(0.5) == -1.0 and light.tail(4.0) == pytest.approx(0.0, abs=1e-15)
    assert light.clearing_time == 4.0
    assert light.passed(light.clearing_time) == pytest.approx(light.vehicles)
    for t in (0.5, 2.0, 5.0):  # conserved: the tail at x_s and the fan hold rho_max L
        tail = light.tail(t)
        count = quad(lambda q, s=t: light.density(np.array([q]), s)[0], tail, t, points=[-t, 0.0])[0]
        assert count == pytest.approx(light.vehicles, rel=1e-10)


def test_red_light_shock_speed_and_bad_input():
    red = RedLight(rho_0=0.3)
    assert red.shock_speed == pytest.approx(-0.3 * 0.7 / 0.7)
    np.testing.assert_array_equal(red.density(np.array([-1.0, -0.5]), 2.0), [0.3, 1.0])
    with pytest.raises(InvalidArgumentError, match="rho_0"):
        RedLight(rho_0=1.2)
    with pytest.raises(InvalidArgumentError, match="u_max"):
        QueueRelease(u_max=0.0)
    with pytest.raises(InvalidArgumentError, match="amplitude"):
        SineTraffic(amplitude=2.0)
