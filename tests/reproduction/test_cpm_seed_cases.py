"""Reproduction of the seed's CPM slides: Burgers (1)-(2), shock tubes (1)-(3), valve closure and
"Valve Action (3)" (CPM sharp, UD and Van Leer smeared)."""

import numpy as np
import pytest

from partflow.cases.cpm_scalar import run_scalar_case
from partflow.cases.cpm_systems import run_shock_tube
from partflow.cases.cpm_water_hammer import head_rise_and_period, run_valve

pytestmark = pytest.mark.reproduction


def test_burgers_step_and_sine_shocks():
    step = run_scalar_case("step", "cpm", 9)
    assert abs(step.shock_positions[0] - (-0.125)) < 1e-12 and step.l1 < 1e-14
    sine = run_scalar_case("sine", "cpm", 128)
    assert abs(sine.shock_positions[0] - 0.5) < 1e-6
    vanleer = run_scalar_case("sine", "vanleer", 128)
    assert sine.l1 < 1e-4 and vanleer.l1 < 1e-3


@pytest.mark.parametrize("tube", ["tube1", "tube2", "tube3"])
def test_shock_tubes_cpm_beats_van_leer_with_far_fewer_particles(tube):
    cpm = run_shock_tube(tube, "cpm", 11, samples=4000)
    vanleer = run_shock_tube(tube, "vanleer", 400)
    assert cpm.size * 5 < vanleer.size
    assert cpm.l1 < 1e-3 * vanleer.l1


def test_valve_action_cpm_sharp_fv_smeared():
    cpm = run_valve("cpm", 11, t_end=8.5, sample_interval=0.01)
    upwind = run_valve("upwind", 200, t_end=8.5, sample_interval=0.01)
    vanleer = run_valve("vanleer", 200, t_end=8.5, sample_interval=0.01)
    assert cpm.extra["max_error"] < 1e-10
    for fv in (upwind, vanleer):
        smeared = np.sum(np.abs(fv.solution[0] / 1e-3) < 0.9)
        assert smeared > 10  # samples between the plateaus: the front is spread over several cells
    rise, period = head_rise_and_period(cpm.x, cpm.solution[0], 1e-3, 0.1)
    assert rise == pytest.approx(1.0, rel=1e-3) and period == pytest.approx(4.0, rel=1e-3)
