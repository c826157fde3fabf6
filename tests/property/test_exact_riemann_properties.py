"""Properties of the exact Euler and shallow-water Riemann solvers over random states, strong and near-vacuum
(near-dry) cases included (:mod:`partflow.exact.euler`, :mod:`partflow.exact.shallow_water`).

- Every shock satisfies the Rankine-Hugoniot relation ``s (U_b - U_a) = F(U_b) - F(U_a)`` and Lax's condition;
  the residual is taken relative to the size of its terms, ``|s| (|U_a| + |U_b|) + |F_a| + |F_b|``, per
  component, and must be below 1e-12 (round-off; the brief's band).
- Across a rarefaction the Riemann invariant of the other family (``u + 2a/(gamma - 1)`` across a left fan,
  ``u - 2a/(gamma - 1)`` across a right one; ``u +- 2c`` for shallow water) and, for the gas, the entropy
  ``p / rho^gamma`` stay those of the outer state, at points inside the fan and in the star state: 1e-12
  relative to the largest term of the problem's invariants, ``max_K |u_K| + 2 a_K/(gamma - 1)``
  (``|u_K| + 2 c_K``: the star velocity is fixed by both sides and carries their round-off), and to the
  entropy; gas states whose density or pressure is subnormal (near vacuum) carry fewer digits and are left
  out.
- The integral conservation law: on a window ``[-L, L]`` wider than every wave at ``t = 1``,
  ``int U(x, 1) dx = L (U_L + U_R) + F(U_L) - F(U_R)``, which any correct self-similar solution satisfies and
  which weighs every state and every wave speed at once. The integral is Gauss-Legendre on each piece between
  the solution's breakpoints, exact there: for the gammas drawn (1.2, 1.4, 5/3, 3) the fans are polynomials in
  ``x/t`` of degree at most 12 (shallow water: 3), and 12 nodes integrate degree 23 exactly. Band 1e-12 of
  ``L (|U_L| + |U_R|) + |F_L| + |F_R|``.
- Gases at rest: sodshock's own shock-tube equation (``sodshock.shock_tube_function``, written in the pressure
  ratio across the shock) vanishes at our star pressure, to 1e-12 of the higher pressure.
"""

import math

import numpy as np
import sodshock
from hypothesis import assume, example, given
from hypothesis import strategies as st

from partflow.exact.euler import euler_conserved, euler_flux, euler_riemann
from partflow.exact.shallow_water import shallow_water_conserved, shallow_water_flux, shallow_water_riemann

BAND = 1e-12
NODES, WEIGHTS = np.polynomial.legendre.leggauss(12)
POLYNOMIAL_GAMMAS = (1.2, 1.4, 5.0 / 3.0, 3.0)
TINY = float(np.finfo(float).tiny)  # below it (subnormal) a float carries fewer digits

log_size = st.floats(-3.0, 3.0)
mach = st.floats(-6.0, 6.0)
vacuum_gap = st.floats(1.0, 12.0)  # near vacuum: u_R - u_L = (1 - 10^-k) du_crit


def _gas(log_rho, log_p, mach_number, gamma):
    rho, p = 10.0 ** log_rho, 10.0 ** log_p
    return rho, mach_number * math.sqrt(gamma * p / rho), p


@st.composite
def gas_problems(draw, gammas=None):
    gamma = draw(st.sampled_from(POLYNOMIAL_GAMMAS) if gammas else st.floats(1.05, 3.0))
    left = _gas(draw(log_size), draw(st.floats(-4.0, 4.0)), draw(mach), gamma)
    right = _gas(draw(log_size), draw(st.floats(-4.0, 4.0)), draw(mach), gamma)
    mode = draw(st.sampled_from(["any", "any", "near vacuum", "vacuum", "left vacuum", "right vacuum"]))
    if mode in ("near vacuum", "vacuum"):
        a_l, a_r = (math.sqrt(gamma * s[2] / s[0]) for s in (left, right))
        du_crit = 2.0 * (a_l + a_r) / (gamma - 1.0)
        factor = 1.0 - 10.0 ** -draw(vacuum_gap) if mode == "near vacuum" else 1.0 + draw(st.floats(0.0, 3.0))
        right = (right[0], left[1] + factor * du_crit, right[2])
    elif mode == "left vacuum":
        left = (0.0, 0.0, 0.0)
    elif mode == "right vacuum":
        right = (0.0, 0.0, 0.0)
    return left, right, gamma


@st.composite
def water_problems(draw):
    g = draw(st.sampled_from([1.0, 9.81]))
    h_l, h_r = 10.0 ** draw(log_size), 10.0 ** draw(log_size)
    u_l, u_r = draw(mach) * math.sqrt(g * h_l), draw(mach) * math.sqrt(g * h_r)
    mode = draw(st.sampled_from(["any", "any", "near dry", "dry", "left dry", "right dry"]))
    if mode in ("near dry", "dry"):
        du_crit = 2.0 * (math.sqrt(g * h_l) + math.sqrt(g * h_r))
        factor = 1.0 - 10.0 ** -draw(vacuum_gap) if mode == "near dry" else 1.0 + draw(st.floats(0.0, 3.0))
        u_r = u_l + factor * du_crit
    elif mode == "left dry":
        h_l = 0.0
    elif mode == "right dry":
        h_r = 0.0
    return (h_l, u_l), (h_r, u_r), g


def _relative_rh_residual(u_a, f_a, u_b, f_b, speed):
    scale = abs(speed) * (np.abs(u_a) + np.abs(u_b)) + np.abs(f_a) + np.abs(f_b)
    return float(np.max(np.abs(speed * (u_b - u_a) - (f_b - f_a)) / scale))


def _assert_lax(outer_speed, speed, star_speed, side):
    """Lax: the characteristics of the shock's family run into it from both sides (``side`` +1: a left
    shock, ``outer > s > star``), to round-off (a zero-strength shock has all three equal)."""
    slack = BAND * (abs(outer_speed) + abs(star_speed))
    assert side * (outer_speed - speed) >= -slack and side * (speed - star_speed) >= -slack


def _conservation_defect(solution, conserved, flux, left, right):
    """Relative defect of the integral conservation law at t = 1 on a window wider than every wave."""
    edges = solution.breakpoints(1.0)
    half = 1.0 + 2.0 * float(np.max(np.abs(edges)))
    cuts = np.concatenate([[-half], edges, [half]])
    integral = np.zeros(conserved(*left).shape)
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        if b > a:
            x = 0.5 * (a + b) + 0.5 * (b - a) * NODES
            integral += 0.5 * (b - a) * conserved(*solution.sample(x, 1.0)) @ WEIGHTS
    u_l, u_r, f_l, f_r = conserved(*left), conserved(*right), flux(*left), flux(*right)
    expected = half * (u_l + u_r) + f_l - f_r
    scale = half * (np.abs(u_l) + np.abs(u_r)) + np.abs(f_l) + np.abs(f_r)
    return float(np.max(np.abs(integral - expected) / scale))


def _at_rest_if_vacuum(state):
    """A vacuum state's velocity is not used; its conserved variables and fluxes are zero."""
    return (0.0, 0.0, 0.0) if state[0] == 0.0 else state


@given(gas_problems())
@example(((1.0, 0.0, 1e5), (1.0, 0.0, 1.0), 1.4))  # pressure ratio 1e5
@example(((1.0, 0.0, 1.0), (1.0, 0.0, 1e5), 1.4))
@example(((1.0, -2.0, 0.4), (1.0, -2.0 + 10.0 * math.sqrt(0.56) * (1.0 - 1e-12), 0.4), 1.4))  # near vacuum
@example(((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 1.4))
# a fast light gas drives a slow shock into a heavy cold one: u_* must come from the heavy side (5.9e-11 else)
@example(((0.0010869901645251298, -4413.454168032478, 749.3343881152842),
          (728.2491598621785, -0.012055537531156495, 0.012399430012149281), 1.2760122940411525))
def test_euler_shocks_satisfy_rankine_hugoniot_and_lax(problem):
    left, right, gamma = problem
    solution = euler_riemann(*left, *right, gamma=gamma)
    stars = ((solution.rho_star_left, solution.u_star_left, solution.p_star),
             (solution.rho_star_right, solution.u_star_right, solution.p_star))
    sides = ((left, stars[0], solution.left_wave, solution.left_speeds[0], +1.0),
             (right, stars[1], solution.right_wave, solution.right_speeds[1], -1.0))
    for outer, star, kind, speed, side in sides:
        if kind != "shock":
            continue
        residual = _relative_rh_residual(euler_conserved(*outer, gamma), euler_flux(*outer, gamma),
                                         euler_conserved(*star, gamma), euler_flux(*star, gamma), speed)
        assert residual < BAND, (outer, star, speed, residual)
        a_outer, a_star = (math.sqrt(gamma * s[2] / s[0]) for s in (outer, star))
        _assert_lax(outer[1] - side * a_outer, speed, star[1] - side * a_star, side)


@given(gas_problems())
@example(((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 1.4))  # Toro's test 2
@example(((1.0, 0.0, 1e5), (1.0, 0.0, 1.0), 1.4))
def test_euler_rarefactions_keep_their_riemann_invariants(problem):
    left, right, gamma = problem
    solution = euler_riemann(*left, *right, gamma=gamma)
    fans = ((left, solution.left_wave, solution.left_speeds, +1.0,
             (solution.rho_star_left, solution.u_star_left, solution.p_star)),
            (right, solution.right_wave, solution.right_speeds, -1.0,
             (solution.rho_star_right, solution.u_star_right, solution.p_star)))
    scale = max(abs(s[1]) + 2.0 * math.sqrt(gamma * s[2] / s[0]) / (gamma - 1.0) for s in (left, right) if s[0])
    for outer, kind, (first, second), side, star in fans:
        if kind != "rarefaction":
            continue
        rho_k, u_k, p_k = outer
        a_k = math.sqrt(gamma * p_k / rho_k)
        invariant, entropy = u_k + side * 2.0 * a_k / (gamma - 1.0), p_k / rho_k ** gamma
        rho, u, p = solution.sample(first + (second - first) * np.linspace(0.0, 1.0, 9)[1:-1], 1.0)
        rho, u, p = np.append(rho, star[0]), np.append(u, star[1]), np.append(p, star[2])  # the star closes it
        wet = (rho >= TINY) & (p >= TINY)
        a = np.sqrt(gamma * p[wet] / rho[wet])
        assert np.max(np.abs(u[wet] + side * 2.0 * a / (gamma - 1.0) - invariant)) <= BAND * scale
        assert np.max(np.abs(p[wet] / rho[wet] ** gamma / entropy - 1.0)) <= BAND


@given(gas_problems(gammas=POLYNOMIAL_GAMMAS))
@example(((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4))
@example(((1.0, 0.0, 1e5), (1.0, 0.0, 1.0), 1.4))
@example(((1.0, -5.0, 0.4), (1.0, 5.0, 0.4), 1.4))  # vacuum generated
def test_euler_solution_satisfies_the_integral_conservation_law(problem):
    left, right, gamma = problem
    solution = euler_riemann(*left, *right, gamma=gamma)

    def conserved(rho, u, p):
        return euler_conserved(rho, u, p, gamma)

    def flux(rho, u, p):
        return euler_flux(rho, u, p, gamma)

    defect = _conservation_defect(solution, conserved, flux, _at_rest_if_vacuum(left), _at_rest_if_vacuum(right))
    assert defect < BAND


@given(st.floats(-3.0, 3.0), st.floats(-5.0, 5.0), st.floats(-3.0, 3.0), st.floats(-5.0, 5.0),
       st.floats(1.05, 3.0))
@example(0.0, 5.0, 0.0, 0.0, 1.4)  # pressure ratio 1e5
@example(0.4, math.log10(0.3), -1.3, math.log10(2e-3), 1.4)  # where sodshock's own iteration fails
def test_gases_at_rest_solve_sodshocks_shock_tube_equation(log_rho_l, log_p_l, log_rho_r, log_p_r, gamma):
    assume(log_p_l != log_p_r)
    rho_l, p_l, rho_r, p_r = (10.0 ** v for v in (log_rho_l, log_p_l, log_rho_r, log_p_r))
    solution = euler_riemann(rho_l, 0.0, p_l, rho_r, 0.0, p_r, gamma=gamma)
    high, low = ((p_l, rho_l), (p_r, rho_r)) if p_l > p_r else ((p_r, rho_r), (p_l, rho_l))
    residual = sodshock.shock_tube_function(solution.p_star, high[0], low[0], high[1], low[1], gamma)
    assert abs(residual) <= BAND * high[0]


@given(water_problems())
@example(((1.0, 0.0), (1e-5, 0.0), 9.81))  # depth ratio 1e5
@example(((1.0, 0.0), (0.0, 0.0), 9.81))  # Ritter
def test_shallow_water_shocks_satisfy_rankine_hugoniot_and_lax(problem):
    left, right, g = problem
    solution = shallow_water_riemann(*left, *right, g=g)
    sides = ((left, (solution.h_star, solution.u_star_left), solution.left_wave, solution.left_speeds[0], +1.0),
             (right, (solution.h_star, solution.u_star_right), solution.right_wave, solution.right_speeds[1], -1.0))
    for outer, star, kind, speed, side in sides:
        if kind != "shock":
            continue
        residual = _relative_rh_residual(shallow_water_conserved(*outer), shallow_water_flux(*outer, g),
                                         shallow_water_conserved(*star), shallow_water_flux(*star, g), speed)
        assert residual < BAND, (outer, star, speed, residual)
        c_outer, c_star = math.sqrt(g * outer[0]), math.sqrt(g * star[0])
        _assert_lax(outer[1] - side * c_outer, speed, star[1] - side * c_star, side)


@given(water_problems())
@example(((1.0, 1.0), (0.2, 3.0), 9.81))  # a transcritical left fan
def test_shallow_water_rarefactions_keep_their_riemann_invariants(problem):
    left, right, g = problem
    solution = shallow_water_riemann(*left, *right, g=g)
    fans = ((left, solution.left_wave, solution.left_speeds, +1.0, solution.u_star_left),
            (right, solution.right_wave, solution.right_speeds, -1.0, solution.u_star_right))
    scale = max(abs(u_k) + 2.0 * math.sqrt(g * h_k) for h_k, u_k in (left, right) if h_k)
    for (h_k, u_k), kind, (first, second), side, u_star in fans:
        if kind != "rarefaction":
            continue
        c_k = math.sqrt(g * h_k)
        h, u = solution.sample(first + (second - first) * np.linspace(0.0, 1.0, 9)[1:-1], 1.0)
        h, u = np.append(h, solution.h_star), np.append(u, u_star)
        assert np.max(np.abs(u + side * 2.0 * np.sqrt(g * h) - (u_k + side * 2.0 * c_k))) <= BAND * scale


@given(water_problems())
@example(((1.0, 0.0), (0.1, 0.0), 9.81))  # Stoker
@example(((2.0, 0.0), (0.0, 0.0), 9.81))  # Ritter
@example(((0.0, 0.0), (2.0, 0.0), 9.81))
@example(((0.5, -3.0), (0.5, 3.0), 9.81))  # a dry bed opens
def test_shallow_water_solution_satisfies_the_integral_conservation_law(problem):
    left, right, g = problem
    solution = shallow_water_riemann(*left, *right, g=g)

    def flux(h, u):
        return shallow_water_flux(h, u, g)

    dry_at_rest = [(0.0, 0.0) if s[0] == 0.0 else s for s in (left, right)]
    assert _conservation_defect(solution, shallow_water_conserved, flux, *dry_at_rest) < BAND
