"""Measured checks of the step studies: particle-count balance, outflow rescaling, divergence, the
particle density in the recirculation, the FV outlet against Poiseuille, the GCI meshes, the sweep's
slope band and the ensemble's prediction interval."""

import math

import numpy as np
import pytest
from scipy import stats

from partflow.errors import InvalidArgumentError
from partflow.fv.step import solve_step_fv
from partflow.mppm.controller import run
from partflow.mppm.diagnostics import cell_counts, region_density, reversed_flow_cells
from partflow.mppm.solver import Settings
from partflow.mppm.step import (
    StepCase,
    StepGeometry,
    interpolated_faces,
    outflow_rescaling_factor,
    particle_count_balance,
    setup,
    zero_gradient_outflow,
)
from partflow.verification.studies.step import _accuracy_checks, armaly_slope_band
from partflow.verification.studies.step_common import armaly_at, armaly_kind
from partflow.verification.studies.step_ensemble import CONFIDENCE, _prediction_half_width
from partflow.verification.studies.step_measures import (
    FVConvergence,
    divergence_check,
    fv_mass_balance_check,
    mppm_measures,
    order_check,
    step_cells_for,
)

CASE = StepCase(100.0, inlet_cells=6, downstream=6.0)


@pytest.fixture(scope="module")
def short_run():
    stepper, state = setup(CASE, Settings())
    run(stepper, state, 1.0)
    return stepper, state


@pytest.fixture(scope="module")
def fv_result():
    return solve_step_fv(StepGeometry(6, downstream=8.0), 100.0, t_end=8.0)


def test_particle_count_balance_is_zero_and_sees_an_uncounted_loss(short_run):
    stepper, state = short_run
    assert state.left > 0 and state.added > 0 and state.removed > 0
    assert particle_count_balance(CASE, state) == 0
    state.positions = state.positions[:-1]  # a particle lost without being counted
    try:
        assert particle_count_balance(CASE, state) == -1
    finally:
        state.positions = np.concatenate([state.positions, state.positions[-1:]])


def test_outflow_rescaling_factor_is_what_zero_gradient_outflow_applies():
    rng = np.random.default_rng(3)
    u = rng.uniform(0.5, 1.5, size=(7, 5))
    factor = outflow_rescaling_factor(u)
    before = u[-2].copy()
    zero_gradient_outflow(u, 0.2)
    assert u[-1] == pytest.approx(factor * before, rel=1e-14)
    assert outflow_rescaling_factor(u) == pytest.approx(factor)  # u[-2] is untouched
    u[-2] = 0.0
    assert math.isnan(outflow_rescaling_factor(u))


def test_mppm_measures_pass_on_a_run_and_fail_on_a_broken_state(short_run):
    stepper, state = short_run
    checks, row = mppm_measures("s", "run", CASE, stepper, state)
    assert all(c.passed for c in checks if c.counts), [(c.name, c.observed) for c in checks if not c.passed]
    assert row["count balance"] == 0 and abs(row["outflow factor - 1"]) < 0.01
    faces = interpolated_faces(stepper, state)[0]
    assert abs(faces[-2].sum() / faces[0].sum() - 1.0) < 0.01  # the interpolated field before the outflow
    broken = type(state)(**{**state.__dict__, "u_face": state.u_face * np.linspace(1.0, 1.1, state.u_face.shape[0])
                            [:, None]})
    mesh = stepper.problem.mesh
    assert not divergence_check("s", "x", mesh, broken.u_face, broken.v_face).passed


def test_region_density_of_a_uniform_lattice_and_of_a_crowded_region():
    mesh = StepGeometry(6, downstream=4.0).mesh()
    centres = np.stack(np.meshgrid(mesh.x_centres(), mesh.y_centres(), indexing="ij"), -1)[mesh.fluid]
    region = np.zeros((mesh.nx, mesh.ny), dtype=bool)
    region[20:30, :4] = True
    rng = np.random.default_rng(0)
    doubled = centres[rng.random(centres.shape[0]) < 0.4]
    cloud = np.concatenate([centres, doubled + 0.1 * mesh.dx])
    uniform = region_density(mesh, cloud, region)
    assert uniform.cells == 40 and abs(uniform.ratio - 1.0) < uniform.half_width
    crowded = np.concatenate([cloud, centres[region[mesh.fluid]] + 0.2 * mesh.dx])
    assert region_density(mesh, crowded, region).ratio > 1.0 + uniform.half_width
    assert cell_counts(mesh, cloud)[mesh.fluid].sum() == cloud.shape[0]
    with pytest.raises(InvalidArgumentError):
        region_density(mesh, cloud, region[1:])


def test_reversed_flow_cells_are_under_the_dividing_streamline():
    mesh = StepGeometry(6, downstream=4.0).mesh()
    u = np.ones((mesh.nx + 1, mesh.ny))
    behind = mesh.x_faces() > 0.5
    u[behind, :2] = -0.5  # reversed flow in the two lowest rows behind x = 0.5 (psi < 0 there) ...
    u[behind, 2] = 2.0  # ... and psi back to dy at the top of the third: its centre has psi = 0
    cells = reversed_flow_cells(mesh, u)
    assert cells[:, :2][mesh.x_centres() > 0.6].all() and not cells[:, 2:].any()
    assert not cells[mesh.x_centres() < 0.0].any()


def test_fv_mass_balance_is_measured_and_sees_a_leaking_outlet(fv_result):
    check, imbalance = fv_mass_balance_check("s", "fv", fv_result)
    assert check.passed and imbalance == check.observed, check.observed
    leaking = fv_result.u_face.copy()
    leaking[-1] *= 0.99
    assert not fv_mass_balance_check("s", "fv", type(fv_result)(**{**fv_result.__dict__, "u_face": leaking}))[0].passed


def test_step_cells_keep_the_geometry_of_the_coarsest_mesh():
    assert step_cells_for((9, 18, 27)) == (8, 16, 24)
    assert step_cells_for((17, 34, 51)) == (16, 32, 48)
    with pytest.raises(InvalidArgumentError):
        step_cells_for((9, 17, 34))


def test_order_check_fails_without_a_gci():
    undefined = FVConvergence(meshes=(9, 18, 27), step_cells=(8, 16, 24), x1=(1.0, 1.0, 1.0), gci=None,
                              note="equal values")
    check = order_check("s", "Re 100", undefined)
    assert math.isnan(check.observed) and not check.passed and "equal values" in check.why


def test_armaly_slope_band_brackets_armaly_and_rejects_a_flat_curve():
    res = np.array([100.0, 200.0, 300.0])
    slope, low, high = armaly_slope_band(res)
    x1 = np.array([armaly_at(r) for r in res])
    assert slope == pytest.approx(np.polyfit(res, x1, 1)[0])
    assert low < slope < high and low > 0.0
    assert high == pytest.approx(np.polyfit(res, x1 * (1 + 0.1 * np.array([-1, 0, 1])), 1)[0])


def test_prediction_half_width():
    assert _prediction_half_width(0.1, 4) == pytest.approx(stats.t.ppf(0.5 + CONFIDENCE / 2, 3) * 0.1
                                                           * math.sqrt(1.25))
    assert math.isnan(_prediction_half_width(0.1, 1))


def test_accuracy_checks_fail_for_ps_in_place_of_sd_and_for_a_wrong_x1():
    from partflow.convergence import grid_convergence_index

    gci = grid_convergence_index((1 / 27, 1 / 18, 1 / 9), (2.796, 2.779, 2.722))
    reference = FVConvergence(meshes=(9, 18, 27), step_cells=(8, 16, 24), x1=(2.722, 2.779, 2.796), gci=gci, note="")

    def verdict(sd, ps):
        checks = _accuracy_checks(100, {("sd", 9): sd, ("ps", 9): ps}, (9,), reference, {9: 2.722}, False,
                                  armaly_kind(False, ""))
        return {c.name.split(":")[1].strip()[:20]: c.passed for c in checks if c.counts}

    assert all(verdict(2.98, 3.32).values())
    assert not all(verdict(3.32, 3.32).values())  # PS where SD is asked: equal errors
    assert list(verdict(2.9, 2.9).values()) == [True, False]  # ... even where both are close to the FV limit
    assert not all(verdict(4.7, 5.0).values())  # a wrong viscosity (x1 of Re 200)


def test_armaly_is_judged_only_on_a_steady_run():
    from partflow.verification.framework import Kind

    assert armaly_kind(True, "") == (Kind.TARGET, "")
    kind, note = armaly_kind(True, "the FV reference on n_h = 34 is not steady at t = 100")
    assert kind is Kind.OBSERVATION and "not judged" in note and "not steady" in note
    assert armaly_kind(False, "")[0] is Kind.OBSERVATION
