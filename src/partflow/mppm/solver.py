"""MPPM time stepping: the projection method of the seed (Hwang's slides "Projection method" to
"Pressure gradient") on moving particles with an embedded pressure mesh.

One step from ``(r^n, u^n)``:

1. intermediate step ``u* = u^n + dt nu lap(u^n)`` with the PS or SD Laplacian of the cloud of
   fluid plus wall particles (explicit, as in the seed), or the safeguard
   ``(I - dt nu L_ff) u* = u^n + dt nu L_fw u_w`` (semi-implicit, BiCGSTAB with a Jacobi
   preconditioner on the assembled sparse operator); then ``r* = r^n + dt u*``;
2. face velocities ``u_e*, v_n*`` by the weighted interpolation (``Settings.face_interpolation``),
   wall faces at the wall velocity;
   the five-point pressure equation (set up once per mesh, :class:`PressureSolver`);
3. final step with the bilinear pressure gradient at each particle:
   ``u^{n+1} = u* - dt grad(p)/rho``, ``r^{n+1} = r* - dt^2 grad(p)/rho``;
4. particles kept inside the box and managed (:func:`manage_particles`), then sorted by cell.
   A particle added into a hole takes the quadratic least-squares interpolation of its
   neighbours (``Settings.refill_interpolation``): holes open and are refilled all the time in a
   shear flow (in the 128^2 cavity at Re 1000 about 2 % of the particles are replaced per step), and
   the weighted average's smoothing, ``~ c r_e^2 lap(u)`` per replacement, would act as an
   artificial viscosity of that many replacements per unit time times ``c r_e^2``.

The steady residual is ``max |u_face(t) - u_face(t - T)| / T`` on the projected (divergence-free)
face field over windows of ``T = steady_window`` time units (particle velocities change along paths
even in a steady flow, Du/Dt != 0, and the face field carries step-to-step noise from the moving
cloud, so a per-step difference never settles).
"""

from __future__ import annotations

import math
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from partflow.errors import InvalidArgumentError, SimulationBlowUpError
from partflow.mesh import PressureMesh
from partflow.mppm.diagnostics import recirculation_flow_rate
from partflow.mppm.impl.diffusion import explicit_diffusion, implicit_diffusion
from partflow.mppm.interpolation import INTERPOLATIONS, face_velocities, interpolate_to_points, pressure_gradient_at
from partflow.mppm.particles import manage_particles
from partflow.mppm.pressure import PressureSolver
from partflow.mppm.time_stepping import convective_time_step, diffusion_number, explicit_diffusion_limit
from partflow.mppm.walls import WallParticles, keep_inside
from partflow.operators import METHODS, ROWS_PER_BLOCK, Box, PaddedLaplacian, padded_laplacian, spatial_order
from partflow.timing import compile_seconds
from partflow.validation import check_choice, check_real

SCHEMES = ("explicit", "implicit")
#: Entries a row block of the Laplacian gets (:meth:`Stepper.laplacian`): BLOCK_MARGIN times its
#: rows times the previous step's entries per row, plus BLOCK_SLACK.
BLOCK_MARGIN = 1.08
BLOCK_SLACK = 128
HISTORY_COLUMNS = ("time", "dt", "residual", "monitor", "particles", "diffusion_number", "max_speed")
Constraint = Callable[[np.ndarray, float], np.ndarray]
Outflow = Callable[[np.ndarray], None]
Fillable = Callable[[np.ndarray], np.ndarray]
Monitor = Callable[[PressureMesh, np.ndarray], float]
WallUpdate = Callable[[WallParticles, np.ndarray, np.ndarray], None]


def _block_rows(n: int) -> np.ndarray:
    """Rows in each block of :data:`partflow.operators.ROWS_PER_BLOCK` of an ``n``-row Laplacian."""
    return np.minimum(ROWS_PER_BLOCK, n - ROWS_PER_BLOCK * np.arange((n + ROWS_PER_BLOCK - 1) // ROWS_PER_BLOCK))


@dataclass(frozen=True)
class Problem:
    """What a case supplies: the mesh, the wall particles and the wall velocity on closed faces.

    Strategies of a through-flow (all optional; the defaults give a closed box):
    ``constrain(positions, margin)`` moves particles back into the fluid region in place and
    returns the mask of particles to keep (False: left through an outlet; default: clip into the
    box, keep all); ``outflow(u_face)`` sets the outflow faces in place after the face
    interpolation; ``fillable(points)`` says which empty particle cells may receive a particle
    (default: all); ``monitor(mesh, u_face)`` is the case's scalar recorded every step in the
    history column ``monitor`` (default: the recirculation flow rate); ``update_walls(walls,
    u_face, v_face)`` sets the velocities of wall particles that follow the flow (outlet particles)
    in place from the last projected face field at the start of each step.
    """

    mesh: PressureMesh
    walls: WallParticles
    closed_u: np.ndarray
    closed_v: np.ndarray
    viscosity: float
    spacing: float
    support: float
    velocity_scale: float
    constrain: Constraint | None = None
    outflow: Outflow | None = None
    fillable: Fillable | None = None
    monitor: Monitor = recirculation_flow_rate
    update_walls: WallUpdate | None = None

    @property
    def influence_radius(self) -> float:
        """``r_e = support * h_p``."""
        return self.support * self.spacing


@dataclass(frozen=True)
class Settings:
    """Numerical choices of a run (all reported in the study set-ups).

    ``diffusion``: "ps" or "sd"; ``scheme``: "explicit" or "implicit"; ``dt``: fixed step or None for
    the CFL rule; ``min_distance`` in spacings; ``blowup_speed`` in units of ``velocity_scale``;
    ``face_interpolation`` and ``refill_interpolation``: "weighted" (the seed's average) or
    "quadratic" (weighted least squares) for the face velocities and for particles added into holes.
    """

    diffusion: str = "sd"
    scheme: str = "implicit"
    cfl: float = 0.5
    dt: float | None = None
    rho: float = 1.0
    min_distance: float = 0.5
    wall_margin: float = 0.5
    max_per_cell: int = 2
    max_condition: float = 1e8
    blowup_speed: float = 10.0
    solver_tolerance: float = 1e-8
    steady_window: float = 1.0
    face_interpolation: str = "weighted"
    refill_interpolation: str = "quadratic"

    def __post_init__(self) -> None:
        check_choice("diffusion", self.diffusion, METHODS)
        check_choice("scheme", self.scheme, SCHEMES)
        check_real("cfl", self.cfl, low=0.0, high=1.0, low_open=True)
        if self.dt is not None:
            check_real("dt", self.dt, low=0.0, low_open=True)
        check_real("rho", self.rho, low=0.0, low_open=True)
        check_real("min_distance", self.min_distance, low=0.0, high=1.0, low_open=True, high_open=True)
        check_real("wall_margin", self.wall_margin, low=0.0, high=0.5, low_open=True)
        check_real("max_condition", self.max_condition, low=1.0)
        check_real("blowup_speed", self.blowup_speed, low=1.0)
        check_real("solver_tolerance", self.solver_tolerance, low=0.0, high=1.0, low_open=True)
        check_real("steady_window", self.steady_window, low=0.0, low_open=True)
        check_choice("face_interpolation", self.face_interpolation, tuple(INTERPOLATIONS))
        check_choice("refill_interpolation", self.refill_interpolation, tuple(INTERPOLATIONS))


@dataclass
class State:
    """Particles, the last projected face field and pressure, time, and the per-step history.

    Particle management totals: ``removed`` (close pairs and crowded cells), ``added`` (holes
    refilled, the inflow included) and ``left`` (removed at an outlet). ``provenance``: the code that
    computed each stretch of steps (kept by :func:`partflow.mppm.controller.run`). Timers:
    ``diffusion_seconds`` (the intermediate step) and ``wall_seconds`` (whole steps) leave out numba's
    compile time, which ``compile_seconds`` holds (:mod:`partflow.timing`).
    """

    positions: np.ndarray
    velocities: np.ndarray
    u_face: np.ndarray
    v_face: np.ndarray
    pressure: np.ndarray
    reference_u: np.ndarray | None = None
    reference_v: np.ndarray | None = None
    time: float = 0.0
    step: int = 0
    reference_time: float = 0.0
    residual: float = math.inf
    diffusion_seconds: float = 0.0
    wall_seconds: float = 0.0
    compile_seconds: float = 0.0
    history: list[tuple[float, ...]] = field(default_factory=list)
    removed: int = 0
    added: int = 0
    left: int = 0
    provenance: list[dict[str, object]] = field(default_factory=list)

    def history_array(self) -> np.ndarray:
        return np.asarray(self.history, dtype=float).reshape(-1, len(HISTORY_COLUMNS))


class Stepper:
    """Advances a :class:`State` of a :class:`Problem` with given :class:`Settings`."""

    def __init__(self, problem: Problem, settings: Settings) -> None:
        self.problem = problem
        self.settings = settings
        self.pressure_solver = PressureSolver(problem.mesh)
        self._entries_per_row: np.ndarray | None = None  # per row block of the last Laplacian
        mesh = problem.mesh
        self.box = Box(lower=mesh.lower, upper=mesh.upper, periodic=(False, False))
        if settings.dt is not None:
            limit = convective_time_step(problem.spacing, problem.velocity_scale, 1.0)
            if settings.dt > limit:
                raise InvalidArgumentError(
                    f"dt = {settings.dt:g} exceeds the convective stability limit h_p/U = {limit:g}; "
                    f"allowed range (0, {limit:g}]")

    def laplacian(self, positions: np.ndarray) -> PaddedLaplacian:
        """PS/SD Laplacian of fluid + wall particles (rows and columns: fluid first, then walls).

        Assembled by :func:`partflow.operators.padded_laplacian` (no counting pass): each block of rows
        gets its rows times the entries per row of the densest of the previous call's blocks around
        it, times :data:`BLOCK_MARGIN`, plus :data:`BLOCK_SLACK`, and stores its unused tail as explicit
        zeros (the first call, and a block that does not fit, take the exact two-pass assembly)."""
        cloud = np.concatenate([positions, self.problem.walls.positions])
        rows = _block_rows(cloud.shape[0])
        capacity = None
        if self._entries_per_row is not None:
            last = self._entries_per_row
            # a block's rows shift by the particles added and removed before it: take the densest
            # of the previous step's blocks around it (and of all for blocks that are new)
            around = np.maximum(np.maximum(last, np.r_[last[1:], last[-1]]), np.r_[last[0], last[:-1]])
            rate = np.r_[around, np.full(max(rows.size - last.size, 0), last.max())][:rows.size]
            capacity = np.ceil(rows * rate * BLOCK_MARGIN).astype(np.int64) + BLOCK_SLACK
        laplacian = padded_laplacian(cloud, self.problem.influence_radius, method=self.settings.diffusion,
                                     box=self.box, block_capacity=capacity, max_condition=self.settings.max_condition)
        self._entries_per_row = laplacian.used / rows
        return laplacian

    def time_step(self, state: State, laplacian: PaddedLaplacian, t_end: float) -> float:
        """``dt`` from the CFL rule (or the fixed ``dt``), capped by the explicit diffusion limit
        and shortened to land on ``t_end``."""
        speed = max(self.problem.velocity_scale, float(np.abs(state.velocities).max(initial=0.0)))
        dt = self.settings.dt or convective_time_step(self.problem.spacing, speed, self.settings.cfl)
        if self.settings.scheme == "explicit":
            limit = explicit_diffusion_limit(laplacian, self.problem.viscosity, rows=state.positions.shape[0])
            if self.settings.dt is not None and dt > limit:
                raise InvalidArgumentError(
                    f"dt = {dt:g} exceeds the explicit diffusion limit {limit:g} of this cloud "
                    f"(diffusion number {diffusion_number(self.problem.viscosity, limit, self.problem.spacing):.3g});"
                    " use scheme='implicit' or a smaller dt")
            dt = min(dt, 0.9 * limit)
        return min(dt, t_end - state.time)

    def diffuse(self, velocities: np.ndarray, laplacian: PaddedLaplacian, dt: float, step: int,
                time: float) -> np.ndarray:
        """Intermediate velocity ``u*`` (explicit or semi-implicit, see the module docstring)."""
        nf = velocities.shape[0]
        a = dt * self.problem.viscosity
        values = np.concatenate([velocities, self.problem.walls.velocities])
        out = velocities.copy()
        csr = (laplacian.starts, laplacian.ends, laplacian.indices, laplacian.data)
        if self.settings.scheme == "explicit":
            explicit_diffusion(*csr, nf, values, a, out)
            return out
        if implicit_diffusion(*csr, nf, values, a, self.settings.solver_tolerance, 500, out) < 0:
            raise SimulationBlowUpError(f"semi-implicit diffusion failed at step {step}, t = {time:.6g}: BiCGSTAB "
                                        "broke down or did not converge in 500 iterations", step=step, time=time)
        return out

    def sample(self, points: np.ndarray, positions: np.ndarray, velocities: np.ndarray,
               method: str = "weighted") -> np.ndarray:
        """Particle velocities (wall particles included) interpolated at ``points`` by ``method``
        (:func:`interpolate_to_points`)."""
        walls = self.problem.walls
        mesh = self.problem.mesh
        return interpolate_to_points(points, np.concatenate([positions, walls.positions]),
                                     np.concatenate([velocities, walls.velocities]),
                                     self.problem.influence_radius, mesh.lower, mesh.upper, method)

    def constrain(self, positions: np.ndarray, margin: float) -> np.ndarray:
        """Move ``positions`` back into the fluid region in place (:attr:`Problem.constrain`, default:
        clip into the box); return the mask of particles to keep."""
        if self.problem.constrain is not None:
            return self.problem.constrain(positions, margin)
        mesh = self.problem.mesh
        keep_inside(positions, mesh.lower, mesh.upper, margin)
        return np.ones(positions.shape[0], dtype=bool)

    def advance(self, state: State, t_end: float = math.inf) -> None:
        """One projection step (module docstring), in place; the step ends at ``t_end`` at the latest."""
        problem, settings, mesh = self.problem, self.settings, self.problem.mesh
        margin = settings.wall_margin * problem.spacing
        if problem.update_walls is not None:
            problem.update_walls(problem.walls, state.u_face, state.v_face)
        started = wallclock.perf_counter()
        with compile_seconds() as jit:
            laplacian = self.laplacian(state.positions)
            dt = self.time_step(state, laplacian, t_end)
            u_star = self.diffuse(state.velocities, laplacian, dt, state.step + 1, state.time)
        state.diffusion_seconds += wallclock.perf_counter() - started - jit.seconds
        if not np.all(np.isfinite(u_star)):
            raise SimulationBlowUpError("the intermediate velocity u* is not finite", step=state.step + 1,
                                        time=state.time)
        r_star = state.positions + dt * u_star
        kept = self.constrain(r_star, margin)
        left = int(kept.size - kept.sum())
        if left:
            r_star, u_star = np.compress(kept, r_star, axis=0), np.compress(kept, u_star, axis=0)
        walls = problem.walls
        u_face, v_face = face_velocities(mesh, np.concatenate([r_star, walls.positions]),
                                         np.concatenate([u_star, walls.velocities]), problem.influence_radius,
                                         problem.closed_u, problem.closed_v, settings.face_interpolation)
        if problem.outflow is not None:
            problem.outflow(u_face)
        pressure, u_face, v_face = self.pressure_solver.project(u_face, v_face, dt, settings.rho)
        gradient = pressure_gradient_at(mesh, pressure, r_star)
        velocities = u_star - dt / settings.rho * gradient
        positions = r_star - dt * dt / settings.rho * gradient
        kept = self.constrain(positions, margin)
        if not kept.all():
            left += int(kept.size - kept.sum())
            positions, velocities = np.compress(kept, positions, axis=0), np.compress(kept, velocities, axis=0)
        positions, velocities, counts = manage_particles(
            positions, velocities, mesh.lower, mesh.upper, problem.spacing, settings.min_distance * problem.spacing,
            settings.max_per_cell, lambda *args: self.sample(*args, settings.refill_interpolation),
            fillable=problem.fillable)
        order = spatial_order(positions, problem.influence_radius, self.box)
        # np.take and np.compress select the rows of an (n, 2) array ~8x faster than fancy indexing
        state.positions, state.velocities = np.take(positions, order, axis=0), np.take(velocities, order, axis=0)
        state.u_face, state.v_face, state.pressure = u_face, v_face, pressure
        state.time += dt
        state.step += 1
        if state.reference_u is None:
            state.reference_u, state.reference_v, state.reference_time = u_face, v_face, state.time
        elif state.time - state.reference_time >= settings.steady_window * (1.0 - 1e-9):
            change = max(np.abs(u_face - state.reference_u).max(), np.abs(v_face - state.reference_v).max())
            state.residual = float(change / (state.time - state.reference_time))
            state.reference_u, state.reference_v, state.reference_time = u_face, v_face, state.time
        state.removed += counts.close_pairs + counts.crowded
        state.added += counts.added
        state.left += left
        speed = float(np.abs(velocities).max()) if np.all(np.isfinite(velocities)) else math.inf
        state.history.append((state.time, dt, state.residual, problem.monitor(mesh, u_face),
                              float(positions.shape[0]), diffusion_number(problem.viscosity, dt, problem.spacing),
                              speed))


Callback = Callable[[State], None]
