"""Backward-facing step: geometry, outflow, separation lengths, MPPM and FV runs, resume, bad input."""

import math

import numpy as np
import pytest

from partflow.errors import InvalidArgumentError
from partflow.fv.step import solve_step_fv
from partflow.io import load_checkpoint, save_checkpoint
from partflow.mesh import PressureMesh
from partflow.mppm.controller import run
from partflow.mppm.solver import Settings
from partflow.mppm.step import (
    StepCase,
    StepGeometry,
    initial_state,
    particle_separation_lengths,
    run_case,
    separation_lengths,
    setup,
    zero_gradient_outflow,
)


def test_geometry_matches_armaly_on_the_mesh():
    g = StepGeometry(17)
    assert g.step_cells == 16 and g.step_height == pytest.approx(16 / 17)
    assert g.height / 1.0 == pytest.approx(1.9412, abs=1e-4)  # Armaly: 1.9423
    mesh = g.mesh()
    assert (mesh.nx, mesh.ny) == (22 * 17, 33)
    assert mesh.blocked.sum() == 34 * 16
    assert mesh.lower == (-2.0, 0.0) and mesh.upper == pytest.approx((20.0, g.height))
    # the parabola carries U_b h = 1 (exactly, by Simpson's rule)
    y = np.linspace(g.step_height, g.height, 3)
    assert (g.inflow(y)[0], g.inflow(y)[2]) == (0.0, 0.0)
    assert (1.0 / 6.0) * (g.inflow(y) * [1, 4, 1]).sum() == pytest.approx(1.0)


def test_constrain_keeps_particles_out_of_the_step_and_removes_outflow():
    g = StepGeometry(8)
    points = np.array([[-1.0, 0.5],   # inside the step, nearer its top -> lifted
                       [-0.01, 0.2],  # inside, nearer its face -> pushed right
                       [5.0, -0.1],   # below the floor -> clipped
                       [25.0, 1.0],   # past the outlet -> removed
                       [3.0, 1.0]])   # fluid -> untouched
    keep = g.constrain(points, 0.05)
    assert keep.tolist() == [True, True, True, False, True]
    assert points[0] == pytest.approx([-1.0, g.step_height + 0.05])
    assert points[1] == pytest.approx([0.05, 0.2])
    assert points[2] == pytest.approx([5.0, 0.05])
    assert np.all(g.in_fluid(points[keep], 0.049))


def _numpy_constrain(g, positions, margin):
    """The NumPy passes StepGeometry.constrain made before it became one numba pass (the reference)."""
    lo, hi = g.lower, g.upper
    np.clip(positions[:, 1], margin, hi[1] - margin, out=positions[:, 1])
    np.maximum(positions[:, 0], lo[0] + margin, out=positions[:, 0])
    x, y = positions[:, 0], positions[:, 1]
    inside = (x < margin) & (y < g.step_height + margin)
    lift = inside & (g.step_height + margin - y <= margin - x)
    positions[lift, 1] = g.step_height + margin
    positions[inside & ~lift, 0] = margin
    return positions[:, 0] < hi[0] - margin


def test_constrain_equals_the_numpy_passes_bit_for_bit():
    g = StepGeometry(8)
    rng = np.random.default_rng(11)
    lo, hi = np.array(g.lower), np.array(g.upper)
    points = lo - 0.2 + rng.random((5000, 2)) * (hi - lo + 0.4)  # beyond every wall, in the step block, past the outlet
    points[:50, 0] = rng.uniform(-0.1, 0.1, 50)  # around the step corner
    points[:50, 1] = g.step_height + rng.uniform(-0.1, 0.1, 50)
    points[50] = np.nan
    margin = 0.5 / 8
    got, expected = points.copy(), points.copy()
    keep = g.constrain(got, margin)
    assert np.array_equal(keep, _numpy_constrain(g, expected, margin))
    assert np.array_equal(got, expected, equal_nan=True)


def test_zero_gradient_outflow_matches_the_inflow():
    u = np.zeros((6, 4))
    u[0] = [0.0, 1.0, 2.0, 1.0]
    u[-2] = [0.1, 0.5, 0.5, 0.1]
    zero_gradient_outflow(u, 0.25)
    assert u[-1].sum() == pytest.approx(u[0].sum())
    assert u[-1] / u[-1].sum() == pytest.approx(u[-2] / u[-2].sum())
    rest = np.zeros((6, 4))
    rest[0] = 1.0
    zero_gradient_outflow(rest, 0.25)
    assert rest[-1] == pytest.approx(np.ones(4))


def test_separation_lengths_from_sign_changes():
    mesh = PressureMesh(20, 4, lower=(-2.0, 0.0), upper=(8.0, 2.0))
    x = mesh.x_faces()
    u = np.ones((21, 4))
    u[:, 0] = np.where(x > 0, x - 3.0, 1.0)   # negative on (0, 3): x1 = 3
    u[:, -1] = np.where((x > 4.0) & (x < 6.0), -1.0, 1.0)
    sep = separation_lengths(mesh, u, step_height=0.5)
    assert sep.x1 == pytest.approx(6.0)
    assert sep.x4 == pytest.approx((4.0 + 0.25) / 0.5) and sep.x5 == pytest.approx((6.0 - 0.25) / 0.5)
    u[:, 0] = -1.0
    assert math.isnan(separation_lengths(mesh, u, 0.5).x1)
    with pytest.raises(InvalidArgumentError, match="shape"):
        separation_lengths(mesh, u[:-1], 0.5)


@pytest.mark.parametrize("kwargs", [{"inlet_cells": 1}, {"downstream": 1.0}, {"upstream": -1.0},
                                    {"upstream": 0.01}])
def test_bad_geometry(kwargs):
    with pytest.raises(InvalidArgumentError):
        StepGeometry(**{"inlet_cells": 8, **kwargs})


@pytest.mark.parametrize("kwargs", [{"reynolds": 0.0}, {"reynolds": -5.0}, {"inlet_cells": 3},
                                    {"reynolds": math.nan}, {"downstream": 0.5}, {"jitter": 1.0},
                                    {"jitter": -0.1}, {"seed": -1}])
def test_bad_case(kwargs):
    with pytest.raises(InvalidArgumentError):
        StepCase(**{"reynolds": 100.0, "inlet_cells": 8, **kwargs})


def test_jittered_lattice_is_seeded_and_stays_in_its_cells():
    """The ensemble members of ``step_ensemble``: the same seed gives the same cloud, another seed
    another one, every particle stays inside its lattice cell, and jitter 0 is the regular lattice."""
    regular = initial_state(StepCase(100.0, inlet_cells=6, downstream=6.0)).positions
    same = [initial_state(StepCase(100.0, inlet_cells=6, downstream=6.0, jitter=0.2, seed=seed)).positions
            for seed in (1, 1, 2)]
    assert np.array_equal(same[0], same[1]) and not np.array_equal(same[0], same[2])
    assert same[0].shape == regular.shape
    spacing = 1.0 / 6
    assert 0.0 < np.abs(same[0] - regular).max() <= 0.1 * spacing + 1e-15
    assert np.array_equal(initial_state(StepCase(100.0, inlet_cells=6, downstream=6.0, seed=3)).positions, regular)


def small(diffusion="sd"):
    return setup(StepCase(100.0, inlet_cells=6, downstream=6.0), Settings(diffusion=diffusion))


@pytest.mark.parametrize("diffusion", ["sd", "ps"])
def test_mppm_step_short_run(diffusion):
    stepper, state = small(diffusion)
    count = state.positions.shape[0]
    run(stepper, state, 2.0)
    mesh, geometry = stepper.problem.mesh, StepCase(100.0, inlet_cells=6, downstream=6.0).geometry()
    assert np.all(np.isfinite(state.velocities))
    assert np.abs(mesh.divergence(state.u_face, state.v_face)).max() < 1e-10
    assert state.u_face[-1].sum() == pytest.approx(state.u_face[0].sum(), rel=1e-12)
    assert np.all(geometry.in_fluid(state.positions, 0.49 * stepper.problem.spacing))
    assert state.positions.shape[0] <= 2 * mesh.fluid.sum() and state.positions.shape[0] > 0.8 * count
    history = state.history_array()
    assert np.isfinite(history[-1, 3]) and history[-1, 3] > 0  # a recirculation behind the step
    assert state.left > 0 and state.added > 0  # outlet removal and inlet injection happen


@pytest.mark.parametrize("method", ["quadratic", "weighted"])
def test_particle_separation_samples_the_near_wall_rows_of_the_particles(method):
    stepper, state = small()
    walls = stepper.problem.walls
    # u = x - 2 + 5 y^2 on fluid and wall particles: linear in x, so the zero crossing of the row
    # y = dy/2 is exact under linear interpolation, at x = 2 - 5 (dy/2)^2; curved in y, which the
    # weighted average smooths (its row is biased by O(r_e^2 u_yy))
    for cloud in (state, walls):
        cloud.velocities[:] = np.c_[cloud.positions[:, 0] - 2.0 + 5.0 * cloud.positions[:, 1] ** 2,
                                    np.zeros(cloud.positions.shape[0])]
    y0 = 0.5 * stepper.problem.mesh.dy
    exact = (2.0 - 5.0 * y0 * y0) / 0.5
    sep = particle_separation_lengths(stepper, state, step_height=0.5, method=method)
    if method == "quadratic":
        assert sep.x1 == pytest.approx(exact, rel=1e-9)
    else:
        assert abs(sep.x1 - exact) > 0.01 * exact
    assert math.isnan(sep.x4)


def test_mppm_step_killed_and_resumed_matches_uninterrupted(tmp_path, resume_matches_uninterrupted):
    resume_matches_uninterrupted(small, 0.8, tmp_path / "checkpoint.npz")


def test_fv_step_conserves_mass_and_separates():
    result = solve_step_fv(StepGeometry(6, downstream=8.0), 100.0, t_end=8.0)
    mesh = result.mesh
    assert np.abs(mesh.divergence(result.u_face, result.v_face)).max() < 1e-10
    assert result.u_face[-1].sum() == pytest.approx(result.u_face[0].sum(), rel=1e-12)
    assert np.all(result.u_face[~np.pad(mesh.fluid, ((1, 0), (0, 0))) & ~np.pad(mesh.fluid, ((0, 1), (0, 0)))] == 0)
    assert 1.0 < result.separation.x1 < 5.0
    assert result.history[-1][0] == pytest.approx(8.0)


@pytest.mark.parametrize("kwargs", [{"reynolds": 0.0}, {"t_end": -1.0}, {"cfl": 2.0}])
def test_fv_step_bad_arguments(kwargs):
    arguments = {"reynolds": 100.0, "t_end": 1.0, **kwargs}
    with pytest.raises(InvalidArgumentError):
        solve_step_fv(StepGeometry(6), arguments.pop("reynolds"), **arguments)


def test_fv_step_continues_from_a_result():
    geometry = StepGeometry(6, downstream=8.0)
    straight = solve_step_fv(geometry, 100.0, t_end=3.0)
    first = solve_step_fv(geometry, 100.0, t_end=1.5)
    continued = solve_step_fv(geometry, 100.0, t_end=3.0, initial=first)
    assert continued.time == pytest.approx(3.0) and continued.steps > first.steps
    assert np.abs(continued.u_face - straight.u_face).max() < 1e-3  # only the cut at t = 1.5 differs
    with pytest.raises(InvalidArgumentError, match="shapes"):
        solve_step_fv(StepGeometry(8, downstream=8.0), 100.0, t_end=3.0, initial=first)


def test_checkpoint_written_before_the_jitter_field_is_resumed(tmp_path):
    """A step checkpoint whose case predates ``jitter``/``seed`` is a regular-lattice run: it is
    resumed (not restarted from t = 0)."""
    case = StepCase(100.0, inlet_cells=6, downstream=6.0)
    settings = Settings(diffusion="sd")
    run_case(case, settings, 0.3, tmp_path, checkpoint_every=5)
    arrays, meta = load_checkpoint(tmp_path / "checkpoint.npz")
    del meta["case"]["jitter"], meta["case"]["seed"]
    meta["state"]["removed"] = marker = 10**9  # a resumed run keeps counting from the checkpoint's tally
    save_checkpoint(tmp_path / "checkpoint.npz", arrays, meta)
    _, state = run_case(case, settings, 0.5, tmp_path, checkpoint_every=5)
    assert state.time == pytest.approx(0.5) and state.removed >= marker
    jittered = StepCase(100.0, inlet_cells=6, downstream=6.0, jitter=0.2, seed=1)
    _, fresh = run_case(jittered, settings, 0.1, tmp_path / "other")
    assert fresh.provenance[0]["from_step"] == 0


@pytest.mark.parametrize(("field", "length"), [("upstream", 2.03), ("downstream", 6.1)])
def test_channel_lengths_must_be_whole_cells(field, length):
    """The mesh would round 2.03 h to 2 h on 17 cells across h: refused, naming the nearest lengths."""
    with pytest.raises(InvalidArgumentError, match=rf"{field} = {length:g} is not a whole number of cells "
                                                   r"\(1/17 each\).*nearest"):
        StepGeometry(17, **{field: length})


def test_cli_names_the_channel_length_flag(capsys, tmp_path):
    from partflow.cli import main
    assert main(["run", "step", "--upstream", "2.03", "--t-end", "1", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("partflow: error: --upstream = 2.03 is not a whole number of cells")
