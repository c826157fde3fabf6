"""The exact Euler Riemann solver (:mod:`partflow.exact.euler`) against published data and an independent code.

(a) Toro, *Riemann Solvers and Numerical Methods for Fluid Dynamics*, 3rd ed., Springer 2009: the initial
data of Table 4.1 (gamma = 1.4) and the exact star pressure and velocity of Table 4.2, to the digits printed
there (a band of half a unit of the last printed digit). Test 5 is the collision of the shocks of tests 3 and
4; its printed data are those star states rounded to six digits, and Table 4.2's test-5 values are those of
the unrounded states: with them the values hold to half a unit; with the printed data the band adds what
rounding the data can move the answer (each datum moved by half a unit of its last digit, the effects summed).

(c) ``sodshock`` (PyPI, in the test extras) solves the shock tube (gases at rest, a rarefaction into the higher
pressure and a shock into the lower) by another route: the shock-tube equation in the pressure ratio across
the shock, solved by ``scipy.optimize.fsolve`` at its default ``xtol = 1.49e-8`` (relative change of the
iterate). The band is 1e-7 relative, a few of that tolerance; positions and profiles are compared at its
sample points away from the waves. ``fsolve`` starts at the higher pressure, where for some tubes (a low
sound speed on the high-pressure side, e.g. ``(rho, p) = (2.5, 0.3 | 0.05, 2e-3)``) sodshock's equation has no
real value and its iteration fails; for every tube, those included, the property tests check that
sodshock's shock-tube equation (``sodshock.shock_tube_function``) vanishes at our star pressure.
"""

import math

import numpy as np
import pytest
import sodshock

from partflow.errors import InvalidArgumentError
from partflow.exact.euler import euler_riemann

# Table 4.1: (rho_L, u_L, p_L, rho_R, u_R, p_R); Table 4.2: (p_*, u_*, rho_*L, rho_*R) as printed.
TORO_DATA = {
    1: ((1.0, 0.0, 1.0, 0.125, 0.0, 0.1), ("0.30313", "0.92745", "0.42632", "0.26557")),
    2: ((1.0, -2.0, 0.4, 1.0, 2.0, 0.4), ("0.00189", "0.00000", "0.02185", "0.02185")),
    3: ((1.0, 0.0, 1000.0, 1.0, 0.0, 0.01), ("460.894", "19.5975", "0.57506", "5.99924")),
    4: ((1.0, 0.0, 0.01, 1.0, 0.0, 100.0), ("46.0950", "-6.19633", "5.99242", "0.57511")),
    5: ((5.99924, 19.5975, 460.894, 5.99242, -6.19633, 46.0950), ("1691.64", "8.68975", "14.2823", "31.0426")),
}
TEST_5_DATA_PRINTED = ("5.99924", "19.5975", "460.894", "5.99242", "-6.19633", "46.0950")


def _half_unit(printed: str) -> float:
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 0.5 * 10.0 ** -decimals


def _star(solution):
    return solution.p_star, solution.u_star_left, solution.rho_star_left, solution.rho_star_right


def _deviations(values, printed):
    return [abs(v - float(p)) for v, p in zip(values, printed, strict=True)]


@pytest.mark.parametrize("test", [1, 2, 3, 4])
def test_toro_tests_1_to_4_star_states_to_the_printed_digits(test):
    data, printed = TORO_DATA[test]
    solution = euler_riemann(*data, gamma=1.4)
    for deviation, value in zip(_deviations(_star(solution), printed), printed, strict=True):
        assert deviation <= _half_unit(value), (test, value, deviation)


def test_toro_test_5_from_the_unrounded_star_states_of_tests_3_and_4():
    three, four = (euler_riemann(*TORO_DATA[k][0], gamma=1.4) for k in (3, 4))
    solution = euler_riemann(three.rho_star_right, three.u_star_right, three.p_star, four.rho_star_left,
                             four.u_star_left, four.p_star, gamma=1.4)
    printed = TORO_DATA[5][1]
    for deviation, value in zip(_deviations(_star(solution), printed), printed, strict=True):
        assert deviation <= _half_unit(value), (value, deviation)
    assert (solution.left_wave, solution.right_wave) == ("shock", "shock")


def test_toro_test_5_from_the_printed_data_within_their_rounding():
    data = [float(d) for d in TEST_5_DATA_PRINTED]
    base = np.array(_star(euler_riemann(*data, gamma=1.4)))
    spread = np.zeros(4)
    for k, printed in enumerate(TEST_5_DATA_PRINTED):
        moves = []
        for sign in (-1.0, 1.0):
            moved = list(data)
            moved[k] += sign * _half_unit(printed)
            moves.append(np.abs(np.array(_star(euler_riemann(*moved, gamma=1.4))) - base))
        spread += np.maximum(*moves)
    printed = TORO_DATA[5][1]
    for deviation, value, extra in zip(_deviations(base, printed), printed, spread, strict=True):
        assert deviation <= _half_unit(value) + extra, (value, deviation, extra)


def test_toro_wave_kinds():
    kinds = {k: (s.left_wave, s.right_wave) for k, s in
             ((k, euler_riemann(*TORO_DATA[k][0])) for k in TORO_DATA)}
    assert kinds == {1: ("rarefaction", "shock"), 2: ("rarefaction", "rarefaction"), 3: ("rarefaction", "shock"),
                     4: ("shock", "rarefaction"), 5: ("shock", "shock")}


SHOCK_TUBES = [  # (rho_L, p_L, rho_R, p_R), gases at rest: Sod, Toro 3 and 4, and strong or odd ratios
    (1.0, 1.0, 0.125, 0.1), (1.0, 1000.0, 1.0, 0.01), (1.0, 0.01, 1.0, 100.0), (1.0, 1e5, 1.0, 1.0),
    (1.0, 1.0, 1.0, 1e5), (0.01, 10.0, 3.0, 0.2), (0.3, 2.5, 0.05, 2e-3),
]


@pytest.mark.parametrize(("rho_l", "p_l", "rho_r", "p_r"), SHOCK_TUBES)
@pytest.mark.parametrize("gamma", [1.4, 5.0 / 3.0])
def test_shock_tubes_agree_with_sodshock(rho_l, p_l, rho_r, p_r, gamma):
    t, band = 0.1, 1e-7
    solution = euler_riemann(rho_l, 0.0, p_l, rho_r, 0.0, p_r, gamma=gamma)
    reach = 1.2 * t * max(abs(s) for s in (*solution.left_speeds, *solution.right_speeds))
    positions, _, values = sodshock.solve((p_l, rho_l, 0.0), (p_r, rho_r, 0.0), (-reach, reach, 0.0), t,
                                          gamma=gamma, npts=4001)
    ours = {"Shock": solution.right_speeds[0] if p_l > p_r else solution.left_speeds[0],
            "Contact Discontinuity": solution.u_star_left}
    if p_l > p_r:
        ours.update({"Head of Rarefaction": solution.left_speeds[0], "Foot of Rarefaction": solution.left_speeds[1]})
    else:
        ours.update({"Head of Rarefaction": solution.right_speeds[1],
                     "Foot of Rarefaction": solution.right_speeds[0]})
    for name, speed in ours.items():
        assert abs(positions[name] - t * speed) <= band * reach, name
    x = values["x"]
    away = np.min(np.abs(x[:, None] - np.array(list(positions.values()))[None, :]), axis=1) > 1e-6 * reach
    rho, u, p = solution.sample(x[away], t)
    for ours_field, theirs in ((rho, values["rho"]), (u, values["u"]), (p, values["p"])):
        scale = np.max(np.abs(theirs)) + (np.max(np.abs(u)) if ours_field is u else 0.0)
        assert np.max(np.abs(ours_field - theirs[away])) <= band * scale


def test_a_transonic_left_fan_is_sonic_at_the_initial_discontinuity():
    """Toro's modified Sod problem (u_L = 0.75, his sec. 6.4): the left fan straddles xi = 0, where u = a."""
    solution = euler_riemann(1.0, 0.75, 1.0, 0.125, 0.0, 0.1)
    head, tail = solution.left_speeds
    assert head < 0.0 < tail
    rho, u, p = solution.sample(np.array([0.0]), 0.2)
    assert u[0] == pytest.approx(math.sqrt(1.4 * p[0] / rho[0]), rel=1e-13)


def test_sampling_returns_the_four_constant_states_of_sod():
    solution = euler_riemann(1.0, 0.0, 1.0, 0.125, 0.0, 0.1, x0=0.5)
    t = 0.25
    head, tail = solution.left_speeds
    shock = solution.right_speeds[0]
    contact = solution.u_star_left
    points = 0.5 + t * np.array([head - 0.1, 0.5 * (tail + contact), 0.5 * (contact + shock), shock + 0.1])
    rho, u, p = solution.sample(points, t)
    np.testing.assert_array_equal(rho, [1.0, solution.rho_star_left, solution.rho_star_right, 0.125])
    np.testing.assert_array_equal(p, [1.0, solution.p_star, solution.p_star, 0.1])
    np.testing.assert_array_equal(u, [0.0, solution.u_star_left, solution.u_star_left, 0.0])


def _fan_state(rho, u, p, gamma, xi, side):
    """Toro's eq. (4.56) (left fan, side +1) and (4.63) (right fan, side -1), written out here."""
    a = math.sqrt(gamma * p / rho)
    base = 2.0 / (gamma + 1.0) + side * (gamma - 1.0) / ((gamma + 1.0) * a) * (u - xi)
    return (rho * base ** (2.0 / (gamma - 1.0)), 2.0 / (gamma + 1.0) * (side * a + 0.5 * (gamma - 1.0) * u + xi),
            p * base ** (2.0 * gamma / (gamma - 1.0)))


@pytest.mark.parametrize("vacuum_side", ["left", "right"])
def test_expansion_into_an_initial_vacuum(vacuum_side):
    gas = (1.0, 0.3, 2.0)
    gamma = 1.4
    a = math.sqrt(gamma * 2.0 / 1.0)
    if vacuum_side == "right":
        solution = euler_riemann(*gas, 0.0, 7.0, 0.0, gamma=gamma)
        front, side, fan_edge = 0.3 + 2.0 * a / (gamma - 1.0), +1.0, 0.3 - a
    else:
        solution = euler_riemann(0.0, -7.0, 0.0, *gas, gamma=gamma)
        front, side, fan_edge = 0.3 - 2.0 * a / (gamma - 1.0), -1.0, 0.3 + a
    assert solution.vacuum == vacuum_side and solution.p_star == 0.0
    assert solution.u_star_left == solution.u_star_right == pytest.approx(front, rel=1e-15)
    t = 2.0
    beyond = t * (front + side * np.array([0.5, 3.0, 40.0]))
    rho, u, p = solution.sample(beyond, t)
    np.testing.assert_array_equal(rho, 0.0)
    np.testing.assert_array_equal(p, 0.0)
    np.testing.assert_allclose(u, beyond / t, rtol=1e-15)
    xi = fan_edge + (front - fan_edge) * np.array([0.01, 0.5, 0.99])
    sampled = solution.sample(t * xi, t)
    for k, field in enumerate(sampled):
        expected = [_fan_state(*gas, gamma, one, side)[k] for one in xi]
        np.testing.assert_allclose(field, expected, rtol=1e-13, atol=1e-15)
    outside = solution.sample(np.array([t * (fan_edge - side)]), t)
    assert [f[0] for f in outside] == [1.0, 0.3, 2.0]


@pytest.mark.parametrize("excess", [0.0, 0.5, 10.0])
def test_vacuum_is_generated_when_the_pressure_positivity_condition_fails(excess):
    gamma, rho, p = 1.4, 1.0, 0.4
    a = math.sqrt(gamma * p / rho)
    du_crit = 4.0 * a / (gamma - 1.0)
    speed = 0.5 * du_crit + excess
    solution = euler_riemann(rho, -speed, p, rho, speed, p, gamma=gamma)
    assert solution.vacuum == "generated" and solution.p_star == 0.0
    front_l, front_r = -speed + 2.0 * a / (gamma - 1.0), speed - 2.0 * a / (gamma - 1.0)
    assert (solution.u_star_left, solution.u_star_right) == pytest.approx((front_l, front_r), rel=1e-15, abs=1e-15)
    if excess > 0.0:
        inside = np.linspace(front_l, front_r, 7)[1:-1]
        rho_s, u_s, p_s = solution.sample(inside, 1.0)
        np.testing.assert_array_equal(rho_s, 0.0)
        np.testing.assert_array_equal(p_s, 0.0)
        np.testing.assert_allclose(u_s, inside, rtol=1e-15)


def test_just_below_the_vacuum_condition_the_star_pressure_is_tiny_and_positive():
    gamma, rho, p = 1.4, 1.0, 0.4
    a = math.sqrt(gamma * p / rho)
    speed = 0.5 * 4.0 * a / (gamma - 1.0) * (1.0 - 1e-6)
    solution = euler_riemann(rho, -speed, p, rho, speed, p, gamma=gamma)
    assert solution.vacuum == "none"
    # two symmetric rarefactions: u_* = 0 and 2 a_L/(gamma - 1) ((p_*/p_L)^z - 1) = -speed, solved by hand
    z = (gamma - 1.0) / (2.0 * gamma)
    expected = p * (1.0 - speed * (gamma - 1.0) / (2.0 * a)) ** (1.0 / z)
    assert 0.0 < solution.p_star == pytest.approx(expected, rel=1e-8)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"gamma": 1.0}, "gamma"), ({"gamma": 0.5}, "gamma"), ({"rho_left": -1.0}, "rho_left"),
    ({"p_right": -0.1}, "p_right"), ({"rho_right": 0.0}, "rho_right"), ({"p_left": 0.0}, "p_left"),
    ({"u_left": math.nan}, "u_left"), ({"p_left": math.inf}, "p_left"), ({"x0": math.nan}, "x0"),
    ({"rho_left": 0.0, "p_left": 0.0, "rho_right": 0.0, "p_right": 0.0}, "rho_left"),
])
def test_non_physical_input_is_refused_naming_the_argument(kwargs, name):
    arguments = {"rho_left": 1.0, "u_left": 0.0, "p_left": 1.0, "rho_right": 0.125, "u_right": 0.0,
                 "p_right": 0.1} | kwargs
    with pytest.raises(InvalidArgumentError, match=name) as error:
        euler_riemann(**arguments)
    assert "\n" not in str(error.value)


def test_sampling_refuses_bad_time_and_positions():
    solution = euler_riemann(1.0, 0.0, 1.0, 0.125, 0.0, 0.1)
    with pytest.raises(InvalidArgumentError, match="t"):
        solution.sample(np.zeros(3), 0.0)
    with pytest.raises(InvalidArgumentError, match="x"):
        solution.sample(np.array([0.0, math.nan]), 1.0)
