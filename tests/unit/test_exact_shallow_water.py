"""The exact shallow-water Riemann solver and the bore relations (:mod:`partflow.exact.shallow_water`)
against closed forms built another way.

Stoker's dam break on a wet bed (Stoker, *Water Waves*, 1957, ch. 10; as in SWASHES, Delestre et al. 2013):
the celerity ``c_m`` of the middle state is the root in ``(c_R, c_L)`` of the polynomial

    -8 c_R^2 c_m^2 (c_L - c_m)^2 + (c_m^2 - c_R^2)^2 (c_m^2 + c_R^2) = 0,

found here by ``numpy.roots``, with ``u_m = 2 (c_L - c_m)`` and shock speed ``u_m h_m / (h_m - h_R)``; in the
fan ``h = (2 c_L - x/t)^2 / (9 g)``, ``u = 2 (c_L + x/t) / 3``. Ritter's dam break on a dry bed is the same fan
up to the front ``x = 2 c_L t``. The bands are round-off: both routes give the celerity to a few ulps
(``1e-12`` relative), the polynomial's root less well where it is near double (a weak jump).
"""

import math

import numpy as np
import pytest

from partflow.errors import InvalidArgumentError
from partflow.exact.shallow_water import bore, conjugate_depth_ratio, shallow_water_riemann

G = 9.81


def _stoker(h_left, h_right, g):
    c_l, c_r = math.sqrt(g * h_left), math.sqrt(g * h_right)
    # expand -8 c_R^2 c^2 (c_L - c)^2 + (c^2 - c_R^2)^2 (c^2 + c_R^2) in powers of c (degree 6 down to 0)
    quartic = np.polymul(np.polymul([1.0, 0.0, -c_r ** 2], [1.0, 0.0, -c_r ** 2]), [1.0, 0.0, c_r ** 2])
    cross = -8.0 * c_r ** 2 * np.polymul([1.0, 0.0, 0.0], np.polymul([-1.0, c_l], [-1.0, c_l]))
    roots = np.roots(np.polyadd(quartic, cross))
    real = [r.real for r in roots if abs(r.imag) < 1e-9 * c_l and c_r < r.real < c_l]
    assert len(real) == 1, roots
    c_m = real[0]
    h_m, u_m = c_m ** 2 / g, 2.0 * (c_l - c_m)
    return h_m, u_m, u_m * h_m / (h_m - h_right), c_m


@pytest.mark.parametrize(("h_left", "h_right"), [(1.0, 0.1), (1.0, 0.5), (10.0, 1e-3), (2.0, 1.9), (1.0, 1e-5)])
def test_wet_dam_break_matches_stoker(h_left, h_right):
    solution = shallow_water_riemann(h_left, 0.0, h_right, 0.0, g=G)
    h_m, u_m, shock, c_m = _stoker(h_left, h_right, G)
    assert (solution.left_wave, solution.right_wave) == ("rarefaction", "shock")
    assert solution.h_star == pytest.approx(h_m, rel=1e-11)
    assert solution.u_star_left == pytest.approx(u_m, rel=1e-11)
    assert solution.right_speeds[0] == pytest.approx(shock, rel=1e-11)
    c_l = math.sqrt(G * h_left)
    assert solution.left_speeds == pytest.approx((-c_l, u_m - c_m), rel=1e-11)
    t = 0.7
    xi = np.linspace(-c_l, u_m - c_m, 9)
    h, u = solution.sample(t * xi, t)
    np.testing.assert_allclose(h, (2.0 * c_l - xi) ** 2 / (9.0 * G), rtol=1e-12)
    np.testing.assert_allclose(u, 2.0 * (c_l + xi) / 3.0, rtol=1e-12, atol=1e-12 * c_l)
    h, u = solution.sample(t * np.array([0.5 * (u_m + shock), 1.01 * shock, -1.01 * c_l]), t)
    np.testing.assert_allclose(h, [h_m, h_right, h_left], rtol=1e-11)


@pytest.mark.parametrize("dry_side", ["right", "left"])
def test_dry_bed_dam_break_is_ritters(dry_side):
    h0 = 2.0
    c0 = math.sqrt(G * h0)
    mirror = 1.0 if dry_side == "right" else -1.0
    solution = (shallow_water_riemann(h0, 0.0, 0.0, 0.0, g=G) if dry_side == "right"
                else shallow_water_riemann(0.0, 0.0, h0, 0.0, g=G))
    assert solution.dry == dry_side and solution.h_star == 0.0
    assert solution.u_star_left == pytest.approx(mirror * 2.0 * c0, rel=1e-15)
    t = 1.5
    xi = np.linspace(-c0, 2.0 * c0, 13)[:-1]
    h, u = solution.sample(mirror * t * xi, t)
    np.testing.assert_allclose(h, (2.0 * c0 - xi) ** 2 / (9.0 * G), rtol=1e-13)
    np.testing.assert_allclose(u, mirror * 2.0 * (c0 + xi) / 3.0, rtol=1e-13, atol=1e-13 * c0)
    beyond = mirror * t * np.array([2.0 * c0 * (1 + 1e-9), 2.5 * c0, 100.0])
    h, u = solution.sample(beyond, t)
    np.testing.assert_array_equal(h, 0.0)
    np.testing.assert_allclose(u, beyond / t, rtol=1e-15)
    h, u = solution.sample(np.array([-mirror * t * 1.01 * c0]), t)
    assert (h[0], u[0]) == (h0, 0.0)


@pytest.mark.parametrize("excess", [0.0, 1.0])
def test_a_dry_bed_opens_when_the_depth_positivity_condition_fails(excess):
    h0 = 0.5
    c0 = math.sqrt(G * h0)
    speed = 2.0 * c0 + excess
    solution = shallow_water_riemann(h0, -speed, h0, speed, g=G)
    assert solution.dry == "generated" and solution.h_star == 0.0
    assert (solution.u_star_left, solution.u_star_right) == pytest.approx((-speed + 2 * c0, speed - 2 * c0), abs=1e-15)
    inside = np.linspace(-excess, excess, 5)
    h, u = solution.sample(inside, 1.0)
    np.testing.assert_array_equal(h, 0.0)
    np.testing.assert_allclose(u, inside, rtol=1e-15)


def test_just_short_of_drying_the_star_depth_is_tiny_and_positive():
    h0 = 0.5
    c0 = math.sqrt(G * h0)
    speed = 2.0 * c0 * (1.0 - 1e-7)
    solution = shallow_water_riemann(h0, -speed, h0, speed, g=G)
    # two symmetric rarefactions: 2 (c_* - c_0) = -speed, so h_* = (c_0 - speed/2)^2 / g
    assert solution.dry == "none" and 0.0 < solution.h_star == pytest.approx((c0 - 0.5 * speed) ** 2 / G, rel=1e-6)


@pytest.mark.parametrize("side", ["left", "right"])
def test_transcritical_fan_is_critical_at_the_initial_step(side):
    """A fan that straddles ``x = x0``: the flow there is critical, ``|u| = c`` (Froude 1)."""
    if side == "left":
        solution = shallow_water_riemann(1.0, 1.0, 0.2, 3.0, g=G)
        head, tail = solution.left_speeds
    else:
        solution = shallow_water_riemann(0.2, -3.0, 1.0, -1.0, g=G)
        tail, head = solution.right_speeds
    assert min(head, tail) < 0.0 < max(head, tail)
    h, u = solution.sample(np.array([0.0]), 0.3)
    assert abs(u[0]) == pytest.approx(math.sqrt(G * h[0]), rel=1e-13)


@pytest.mark.parametrize("froude", [1.0, 1.5, 3.0, 10.0])
def test_belanger_ratio(froude):
    ratio = conjugate_depth_ratio(froude)
    # the ratio r solves r (r + 1) / 2 = Fr^2, the momentum balance of the jump in its frame
    assert 0.5 * ratio * (ratio + 1.0) == pytest.approx(froude ** 2, rel=1e-14)


@pytest.mark.parametrize("direction", ["left", "right"])
@pytest.mark.parametrize(("h_ahead", "u_ahead", "h_behind"), [(1.0, 0.0, 1.5), (2.0, 0.8, 3.1), (0.5, -1.2, 4.0)])
def test_bore_satisfies_the_jump_relations_and_is_the_riemann_shock(direction, h_ahead, u_ahead, h_behind):
    jump = bore(h_ahead, u_ahead, h_behind, g=G, direction=direction)
    assert h_behind / h_ahead == pytest.approx(conjugate_depth_ratio(jump.froude), rel=1e-13)
    w = jump.speed
    assert jump.froude == pytest.approx(abs(u_ahead - w) / math.sqrt(G * h_ahead), rel=1e-15)
    mass = h_behind * (jump.u_behind - w) - h_ahead * (u_ahead - w)
    momentum = (h_behind * (jump.u_behind - w) ** 2 + 0.5 * G * h_behind ** 2
                - h_ahead * (u_ahead - w) ** 2 - 0.5 * G * h_ahead ** 2)
    assert abs(mass) <= 1e-14 * h_behind * (abs(jump.u_behind) + abs(w))
    assert abs(momentum) <= 1e-13 * G * h_behind ** 2
    if direction == "left":  # the water ahead lies left of the bore: a 1-shock, no 2-wave
        solution = shallow_water_riemann(h_ahead, u_ahead, h_behind, jump.u_behind, g=G)
        kind, speed = solution.left_wave, solution.left_speeds[0]
    else:
        solution = shallow_water_riemann(h_behind, jump.u_behind, h_ahead, u_ahead, g=G)
        kind, speed = solution.right_wave, solution.right_speeds[0]
    assert kind == "shock" and speed == pytest.approx(w, rel=1e-12, abs=1e-12)
    assert solution.h_star == pytest.approx(h_behind, rel=1e-12)
    assert solution.u_star_left == pytest.approx(jump.u_behind, rel=1e-12, abs=1e-12)


def test_a_tidal_bore_runs_upstream_against_the_river():
    """River flowing seaward (+x) at 1 m/s, 2 m deep; the tide lifts it to 3.5 m: the bore runs up river."""
    jump = bore(2.0, 1.0, 3.5, g=G, direction="left")
    assert jump.speed < 0.0 and jump.u_behind < 1.0 and jump.froude > 1.0


@pytest.mark.parametrize(("call", "name"), [
    (lambda: shallow_water_riemann(-1.0, 0.0, 1.0, 0.0), "h_left"),
    (lambda: shallow_water_riemann(1.0, 0.0, -1e-3, 0.0), "h_right"),
    (lambda: shallow_water_riemann(0.0, 0.0, 0.0, 0.0), "h_left"),
    (lambda: shallow_water_riemann(1.0, math.nan, 1.0, 0.0), "u_left"),
    (lambda: shallow_water_riemann(1.0, 0.0, math.inf, 0.0), "h_right"),
    (lambda: shallow_water_riemann(1.0, 0.0, 1.0, 0.0, g=0.0), "g"),
    (lambda: shallow_water_riemann(1.0, 0.0, 1.0, 0.0, g=-9.81), "g"),
    (lambda: bore(1.0, 0.0, 0.9), "h_behind"),
    (lambda: bore(0.0, 0.0, 0.9), "h_ahead"),
    (lambda: bore(1.0, 0.0, 2.0, direction="up"), "direction"),
    (lambda: conjugate_depth_ratio(0.5), "froude"),
])
def test_non_physical_input_is_refused_naming_the_argument(call, name):
    with pytest.raises(InvalidArgumentError, match=name) as error:
        call()
    assert "\n" not in str(error.value)
