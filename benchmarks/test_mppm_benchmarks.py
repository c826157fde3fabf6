"""MPPM speed benchmarks (pytest-benchmark; not timed tests).

Run: ``pytest benchmarks/test_mppm_benchmarks.py --benchmark-only``. Each benchmark evolves the 128^2
cavity (Re 1000, 1 particle per cell, r_e = 3.1 h_p, about 30 neighbours) for 40 steps from rest first
so the cloud is no longer a lattice, then times one piece of a step. ``extra_info`` carries the
particle count, so particle-steps per second = particles / median time. The full step and its parts
(Laplacian assembly, semi-implicit solve, face interpolation, particle management) run with 1 and 2
numba threads (the ``threads`` fixture); ``benchmarks/report.py`` sets the parts beside the step.
"""

import copy

import numpy as np
import pytest

from partflow.mppm.cavity import CavityCase, setup
from partflow.mppm.controller import run
from partflow.mppm.interpolation import face_velocities
from partflow.mppm.particles import manage_particles
from partflow.mppm.pressure import PressureSolver
from partflow.mppm.solver import Settings
from partflow.mppm.walls import keep_inside

MESH = 128


#: The full step runs in blocks, all methods and thread counts of a block before the next block, so
#: that on a shared host a slow stretch of a few tens of seconds slows every configuration alike
#: instead of one; ``benchmarks/report.py`` pools the rounds of the blocks.
BLOCKS = 5
BLOCK_ROUNDS = 6


@pytest.fixture(scope="module")
def evolved_clouds():
    """The 128^2 cavity at Re 1000, evolved 40 steps from rest with PS and with SD."""
    clouds = {}
    for method in ("ps", "sd"):
        stepper, state = setup(CavityCase(1000.0, MESH), Settings(diffusion=method))
        run(stepper, state, 40 * 0.5 / MESH)
        clouds[method] = stepper, state
    return clouds


@pytest.fixture(params=["ps", "sd"])
def evolved(request, evolved_clouds):
    """``(stepper, state)`` of one evolved cloud, for the part benchmarks (which leave it unchanged)."""
    return evolved_clouds[request.param]


@pytest.mark.parametrize("threads", [1, 2], indirect=True, ids=lambda t: f"threads{t}")
@pytest.mark.parametrize("method", ["ps", "sd"])
@pytest.mark.parametrize("block", range(BLOCKS), ids=lambda b: f"block{b}")
def test_full_step(benchmark, evolved_clouds, block, method, threads):
    """One step, ``BLOCK_ROUNDS`` rounds after a warm-up round per block, on a copy of the evolved
    state (the part benchmarks see the cloud at 40 steps, as the particle counts say)."""
    stepper, state = evolved_clouds[method][0], copy.deepcopy(evolved_clouds[method][1])
    benchmark.extra_info.update(particles=int(state.positions.shape[0]), threads=threads, method=method,
                                block=block)
    benchmark.pedantic(stepper.advance, args=(state,), rounds=BLOCK_ROUNDS, iterations=1, warmup_rounds=1)


def test_diffusion_operator(benchmark, evolved, threads):
    """Assembly of the PS/SD Laplacian of the moved cloud plus the semi-implicit solve (the seed's 'diffusion')."""
    stepper, state = evolved
    dt = 0.5 / MESH

    def diffusion():
        return stepper.diffuse(state.velocities, stepper.laplacian(state.positions), dt, state.step, state.time)

    benchmark.extra_info.update(particles=int(state.positions.shape[0]), threads=threads)
    benchmark.pedantic(diffusion, rounds=10, iterations=1, warmup_rounds=1)


@pytest.mark.parametrize("method", ["weighted", "quadratic"])
def test_face_interpolation(benchmark, evolved, threads, method):
    """Interpolation of particle (and wall) velocities to every open face: the seed's weighted
    average (what a step uses) and the quadratic least-squares fit (what refilled particles use)."""
    stepper, state = evolved
    problem = stepper.problem
    cloud = np.concatenate([state.positions, problem.walls.positions])
    values = np.concatenate([state.velocities, problem.walls.velocities])
    benchmark.extra_info.update(particles=int(state.positions.shape[0]), threads=threads, method=method)
    benchmark.pedantic(face_velocities, args=(problem.mesh, cloud, values, problem.influence_radius,
                                              problem.closed_u, problem.closed_v, method),
                       rounds=10, iterations=1, warmup_rounds=1)


def test_laplacian_assembly(benchmark, evolved, threads):
    """The PS/SD Laplacian of the cloud plus wall particles (neighbour search included), as a step builds it."""
    stepper, state = evolved
    benchmark.extra_info.update(particles=int(state.positions.shape[0]), threads=threads)
    benchmark.pedantic(stepper.laplacian, args=(state.positions,), rounds=10, iterations=1, warmup_rounds=1)


def test_semi_implicit_solve(benchmark, evolved, threads):
    """``(I - dt nu L) u* = u + dt nu L_fw u_w`` on the assembled Laplacian (BiCGSTAB, both components)."""
    stepper, state = evolved
    laplacian = stepper.laplacian(state.positions)
    benchmark.extra_info.update(particles=int(state.positions.shape[0]), threads=threads)
    benchmark.pedantic(stepper.diffuse, args=(state.velocities, laplacian, 0.5 / MESH, state.step, state.time),
                       rounds=10, iterations=1, warmup_rounds=1)


def test_particle_management(benchmark, evolved, threads):
    """Close pairs, crowded cells and holes (refilled by the quadratic fit) after the particles moved by dt."""
    stepper, state = evolved
    problem, settings = stepper.problem, stepper.settings
    moved = state.positions + 0.5 / MESH * state.velocities
    keep_inside(moved, problem.mesh.lower, problem.mesh.upper, settings.wall_margin * problem.spacing)

    def manage():
        return manage_particles(moved, state.velocities, problem.mesh.lower, problem.mesh.upper, problem.spacing,
                                settings.min_distance * problem.spacing, settings.max_per_cell,
                                lambda *args: stepper.sample(*args, settings.refill_interpolation))

    benchmark.extra_info.update(particles=int(state.positions.shape[0]), threads=threads)
    benchmark.pedantic(manage, rounds=10, iterations=1, warmup_rounds=1)


def test_pressure_solve(benchmark, evolved):
    stepper, state = evolved
    solver = stepper.pressure_solver
    u, v = state.u_face + 0.01, state.v_face.copy()
    u[[0, -1]] = 0.0
    result = benchmark.pedantic(solver.project, args=(u, v, 0.5 / MESH), rounds=20, iterations=1, warmup_rounds=1)
    assert np.abs(solver.mesh.divergence(result[1], result[2])).max() < 1e-10


@pytest.fixture(scope="module")
def evolved_steps():
    """The backward-facing step, Re 389, 34 cells across the inlet (the finest mesh of reports/step.md; about
    50k fluid particles), evolved 40 steps from rest with PS and with SD."""
    from partflow.mppm.step import StepCase
    from partflow.mppm.step import setup as step_setup

    clouds = {}
    for method in ("ps", "sd"):
        stepper, state = step_setup(StepCase(389.0, inlet_cells=34), Settings(diffusion=method))
        run(stepper, state, 40 * 0.5 / 34 / 1.5)
        clouds[method] = stepper, state
    return clouds


@pytest.mark.parametrize("threads", [1, 2], indirect=True, ids=lambda t: f"threads{t}")
@pytest.mark.parametrize("method", ["ps", "sd"])
@pytest.mark.parametrize("block", range(BLOCKS), ids=lambda b: f"block{b}")
def test_step_full_step(benchmark, evolved_steps, block, method, threads):
    """One MPPM step of the backward-facing step (inflow injection, outlet removal, blocked-cell pressure
    mesh), in blocks as :func:`test_full_step`."""
    stepper, state = evolved_steps[method][0], copy.deepcopy(evolved_steps[method][1])
    benchmark.extra_info.update(particles=int(state.positions.shape[0]), threads=threads, method=method,
                                case="step n_h 34", block=block)
    benchmark.pedantic(stepper.advance, args=(state,), rounds=BLOCK_ROUNDS, iterations=1, warmup_rounds=1)


@pytest.mark.parametrize("method", ["schur", "splu"])
def test_step_pressure_solve(benchmark, evolved_steps, method):
    """The projection on the step's blocked-cell mesh (748 x 66 cells), face correction included, by the
    solver a step uses ("schur": two DCT rectangles, one transform pair each, and a 35 x 35 triangular
    pair) and by the sparse factorisation of the assembled matrix ("splu": a pair of triangular solves)."""
    stepper, state = evolved_steps["sd"]
    solver = PressureSolver(stepper.pressure_solver.mesh, method)
    u, v = state.u_face + 0.01, state.v_face.copy()
    closed_x = ~solver.mesh.open_x_faces()
    u[closed_x] = state.u_face[closed_x]
    benchmark.extra_info.update(cells=int(solver.mesh.fluid.sum()), method=method)
    result = benchmark.pedantic(solver.project, args=(u, v, 0.5 / 34 / 1.5), rounds=20, iterations=1, warmup_rounds=1)
    assert np.abs(solver.mesh.divergence(result[1], result[2])[solver.mesh.fluid]).max() < 1e-10
