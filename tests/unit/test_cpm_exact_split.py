"""Issue 16, problem 3: CPM's wave split takes the wave kinds, states and speeds from the exact Riemann
solution, neighbouring shocks converge to the exact middle state, and the L1 error is measured
exactly enough (piecewise between break points) to see a shock displaced by 1e-7."""

import numpy as np
import pytest

from partflow.cases.cpm_systems import run_shock_tube
from partflow.cli import main
from partflow.cpm.norms import piecewise_l1
from partflow.cpm.waves import make_wave, riemann_waves
from partflow.errors import InvalidArgumentError
from partflow.exact import isothermal_riemann, isothermal_shock_partner
from partflow.systems.characteristic import IsothermalSystem, satisfies_lax

SYSTEM = IsothermalSystem()


def _w(h, v):
    return SYSTEM.invariants(np.array([h]), np.array([v]))[:, 0]


@pytest.mark.parametrize("h_left", [8.0, 8.5, 9.0, 10.0, 11.0, 11.5, 12.0])
def test_two_shock_of_a_strong_tube_is_a_shock_particle(h_left):
    """h_L in about [8.5, 11.5] gave a rarefaction pair for the 2-shock (Newton from a mean-speed guess
    landed on the other branch of the Hugoniot locus, Lax then failed)."""
    waves = riemann_waves(SYSTEM, _w(h_left, 0.0), _w(0.0, 0.0))
    exact = isothermal_riemann(h_left, 0.0, 0.0, 0.0)
    assert [w.is_shock for w in waves] == [k == "shock" for k in exact.wave_kinds]
    assert waves[1].sigma == pytest.approx(exact.shock_speeds[1], rel=1e-14)


@pytest.mark.parametrize("states,t_end", [((10.0, 0.0, 0.0, 0.0), 0.06), ((40.0, 0.0, 0.0, 0.0), 0.01),
                                          ((0.0, 3.0, 0.0, -3.0), 0.25)])
def test_issue_reproducers_are_exact(states, t_end):
    """The three reproducers of the issue: L1 1.1e-1, a singular Rankine-Hugoniot Jacobian, and a shock
    6.3e-7 off (the 8-sweep fixed point between the two shocks of the collision had not converged)."""
    size = 11 if states[1] == 3.0 else 21
    result = run_shock_tube("tube1", "cpm", size, states=states, t_end=t_end)
    assert result.l1 < 1e-12
    found = sorted(result.shock_positions)
    assert len(found) == len(result.exact_shock_positions)
    assert np.max(np.abs(np.array(found) - np.array(sorted(result.exact_shock_positions))), initial=0.0) < 1e-13
    assert result.extra["rh_residual"] < 1e-14 and result.extra["lax_margin"] > 0.0


def test_cli_reproducer_prints_a_round_off_error(capsys, tmp_path):
    assert main(["run", "shocktube", "--states", "10", "0", "0", "0", "--t-end", "0.06", "--method", "cpm",
                 "--size", "21", "--out", str(tmp_path)]) == 0
    l1 = float(capsys.readouterr().out.split("L1")[1].split()[0])
    assert l1 < 1e-12


def test_make_wave_rejects_states_not_joined_by_one_wave():
    with pytest.raises(InvalidArgumentError, match="not joined by a 1-shock"):
        make_wave(SYSTEM, 1, _w(1.0, 0.0), _w(0.0, 0.0))  # a 2-jump with v unchanged is not a 2-shock
    with pytest.raises(InvalidArgumentError, match="rarefaction"):
        make_wave(SYSTEM, 0, _w(0.0, 0.0), _w(-1.0, 0.5))  # w+ changes across a 1-fan


def test_piecewise_l1_sees_a_small_shock_offset():
    """A jump of 1 displaced by 1e-7 gives exactly 1e-7, which 20 000 samples on [0, 1] cannot resolve."""
    d = 1e-7
    x0 = 0.5 + 0.3e-4  # not on a sample midpoint

    def difference(x):
        return np.where(x < x0, 1.0, 0.0) - np.where(x < x0 + d, 1.0, 0.0)

    assert piecewise_l1(difference, np.array([x0, x0 + d]), 0.0, 1.0) == pytest.approx(d, rel=1e-9)
    samples = (np.arange(20_000) + 0.5) / 20_000
    assert np.mean(np.abs(difference(samples))) == 0.0
    with pytest.raises(InvalidArgumentError, match="low"):
        piecewise_l1(difference, np.array([]), 1.0, 0.0)


@pytest.mark.parametrize("family", [0, 1])
@pytest.mark.parametrize("strength", [1e-9, 0.3, 4.0, 12.0])
def test_isothermal_shock_states_follow_the_exact_shock_curve(family, strength):
    """Shock states from the incoming invariants on the exact curve (no Newton from a guess): the
    outgoing invariant and the speed of the exact shock of that strength, to round-off, and a
    compressive shock exactly when the incoming invariant behind exceeds the one ahead."""
    ahead = (0.3, -0.2)
    h_behind = ahead[0] + strength
    v_behind, speed = isothermal_shock_partner(*ahead, h_behind, family)
    behind = _w(h_behind, v_behind)
    start = _w(*ahead)
    guess = behind.copy()
    guess[1 - family] = 123.0  # the outgoing invariant is recomputed, whatever it held
    left, right = (start, guess) if family == 0 else (guess, start)
    wl, wr, sigma = SYSTEM.shock_states(family, left, right, sigma_guess=-1e6)
    got_behind = wr if family == 0 else wl
    assert got_behind == pytest.approx(behind, rel=1e-14, abs=1e-14)
    assert sigma == pytest.approx(speed, rel=1e-14)
    assert satisfies_lax(SYSTEM, family, wl, wr, sigma)


def test_shock_residuals_expose_a_wrong_speed():
    from partflow.cpm.system_cpm import SystemCPM

    solver = SystemCPM.from_profile(SYSTEM, lambda x: np.where(x < 0.5, 2.0, 1.0), lambda x: 0.0 * x, x_left=0.0,
                                    x_right=1.0, count=11, jumps=(0.5,), add_spacing=0.1)
    (relative, margin, scale), = solver.shock_residuals()
    assert relative < 1e-15 and margin > 0.0 and 1.0 < scale < 2.0  # the 2-shock from (h_*, v_*) to (1, 0)
    solver.shocks[0].sigma *= 1.001
    assert solver.shock_residuals()[0][0] > 1e-5
