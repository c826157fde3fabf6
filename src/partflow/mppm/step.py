"""Case ``step``: the backward-facing step of Armaly et al. (1983) (Hwang's slides "Backward facing step flow").

Geometry (lengths in units of the inlet-channel height ``h = 1``): an inlet channel
``-L_u < x < 0``, ``S < y < H`` upstream of the step, the expanded channel ``0 < x < L_d``,
``0 < y < H`` behind it, expansion ratio ``H/h = 1 + S/h`` with Armaly's ``S/h = 0.9423``. The
pressure mesh has square cells of side ``h/n_h``; the step is the block of ``n_s x n_u`` blocked cells
with ``n_s = round(0.9423 n_h)`` unless given, so the discrete step height is ``S = n_s/n_h``
(0.941 for ``n_h = 17`` and 34: the geometry is identical on those meshes, 0.1 % below Armaly's).

Flow: fully developed inflow ``u(-L_u, y) = 6 U_b (y - S)(H - y)/h^2`` with bulk velocity
``U_b = 1``; ``Re = U_b 2h / nu`` (Armaly's hydraulic-diameter definition), so ``nu = 2/Re``; no-slip
walls; fluid at rest at ``t = 0``.

Outflow condition (documented choice): the normal velocity on the outlet faces ``x = L_d`` has zero
streamwise gradient, ``u(L_d, y) = u(L_d - dx, y)``, rescaled so that the outflow equals the inflow;
the outlet faces are then closed faces of the pressure equation (homogeneous Neumann), whose
compatibility condition the rescaling satisfies. Particles that cross the outlet are removed;
particles enter through the inlet by the hole-filling rule of :func:`manage_particles` (an empty
particle cell at the inlet gets a particle with the interpolated inflow velocity), so the particle
count stays bounded. No-slip and the inflow enter the Laplacian through wall particles (one layer on
every wall and on the inlet, which carries the inflow profile); the outlet has none, so the particle
Laplacian is one-sided there.

Reattachment length ``x1``: the first change of sign from negative to positive of the near-wall
velocity (the first row of x-faces, ``y = dy/2``, proportional to the wall shear) on the lower wall
behind the step, by linear interpolation; ``x4 < x < x5``: the separated region on the upper wall
(Armaly's notation), where it appears. :func:`separation_lengths` reads these rows from the projected
face field; :func:`particle_separation_lengths` samples the particle velocities at the same points
with the quadratic least-squares interpolation. The face field is the seed's weighted average over
``r_e = 3.1 h_p``, which next to a wall is one-sided and biased towards the faster interior (17 %
high at the first face of a lattice in Poiseuille flow), so the particle sample is the measurement
of the MPPM solution; both are reported.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.mesh import PressureMesh
from partflow.mppm.controller import run_resumable
from partflow.mppm.impl.kernels import clip_out_of_step
from partflow.mppm.interpolation import face_velocities
from partflow.mppm.particles import seed_lattice
from partflow.mppm.solver import Callback, Problem, Settings, State, Stepper
from partflow.mppm.walls import WallParticles
from partflow.validation import check_integer, check_real

ARMALY_STEP_RATIO = 0.9423
BULK_VELOCITY = 1.0


def _check_whole_cells(name: str, length: float, inlet_cells: int) -> None:
    """``length`` (in units of ``h``) must span a whole number of the mesh's cells ``1/inlet_cells``:
    the mesh would otherwise round it, and the run would not be the channel the user asked for."""
    cells = length * inlet_cells
    if abs(cells - round(cells)) > 1e-9 * max(1.0, cells):
        below, above = math.floor(cells) / inlet_cells, math.ceil(cells) / inlet_cells
        raise InvalidArgumentError(f"{name} = {length:g} is not a whole number of cells (1/{inlet_cells} each); "
                                   f"allowed: multiples of 1/{inlet_cells}, the nearest {below:.10g} and {above:.10g}")


@dataclass(frozen=True)
class StepGeometry:
    """Backward-facing step on a mesh with ``inlet_cells`` square cells across the inlet height ``h = 1``.

    ``step_cells``: cells across the step height (0: ``round(0.9423 inlet_cells)``); ``upstream`` and
    ``downstream``: the lengths ``L_u`` and ``L_d`` in units of ``h``, each a whole number of cells.
    """

    inlet_cells: int = 17
    step_cells: int = 0
    upstream: float = 2.0
    downstream: float = 20.0

    def __post_init__(self) -> None:
        check_integer("inlet_cells", self.inlet_cells, minimum=2, maximum=512)
        check_integer("step_cells", self.step_cells, minimum=0, maximum=1024)
        check_real("upstream", self.upstream, low=0.0, high=100.0)
        check_real("downstream", self.downstream, low=2.0, high=500.0)
        if self.step_cells == 0:
            object.__setattr__(self, "step_cells", max(1, round(ARMALY_STEP_RATIO * self.inlet_cells)))
        cells_up = round(self.upstream * self.inlet_cells)
        if cells_up < 1:
            raise InvalidArgumentError(f"upstream = {self.upstream:g} is shorter than one cell (1/{self.inlet_cells}); "
                                       f"allowed: upstream >= {1.0 / self.inlet_cells:g}")
        for name, length in (("upstream", self.upstream), ("downstream", self.downstream)):
            _check_whole_cells(name, length, self.inlet_cells)

    @property
    def cell(self) -> float:
        return 1.0 / self.inlet_cells

    @property
    def step_height(self) -> float:
        """``S = n_s/n_h`` (in units of ``h``)."""
        return self.step_cells * self.cell

    @property
    def height(self) -> float:
        """``H = h + S``."""
        return 1.0 + self.step_height

    @property
    def upstream_length(self) -> float:
        return round(self.upstream * self.inlet_cells) * self.cell

    @property
    def downstream_length(self) -> float:
        return round(self.downstream * self.inlet_cells) * self.cell

    @property
    def lower(self) -> tuple[float, float]:
        return (-self.upstream_length, 0.0)

    @property
    def upper(self) -> tuple[float, float]:
        return (self.downstream_length, self.height)

    def mesh(self) -> PressureMesh:
        """Pressure mesh of the box with the step's cells blocked."""
        nu = round(self.upstream * self.inlet_cells)
        nx = nu + round(self.downstream * self.inlet_cells)
        ny = self.inlet_cells + self.step_cells
        blocked = np.zeros((nx, ny), dtype=bool)
        blocked[:nu, : self.step_cells] = True
        return PressureMesh(nx, ny, lower=self.lower, upper=self.upper, blocked=blocked)

    def inflow(self, y: np.ndarray) -> np.ndarray:
        """Parabolic inflow ``u = 6 U_b (y - S)(H - y)/h^2`` (zero outside the inlet)."""
        y = np.asarray(y, dtype=float)
        return np.where((y > self.step_height) & (y < self.height),
                        6.0 * BULK_VELOCITY * (y - self.step_height) * (self.height - y), 0.0)

    def in_fluid(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True for points in the fluid region shrunk by ``margin`` (box walls and the step)."""
        x, y = points[:, 0], points[:, 1]
        in_box = (y > margin) & (y < self.height - margin) & (x > self.lower[0]) & (x < self.upper[0])
        in_step = (x < margin) & (y < self.step_height + margin)
        return in_box & ~in_step

    def constrain(self, positions: np.ndarray, margin: float) -> np.ndarray:
        """Put particles that crossed a wall back at distance ``margin`` (in place; the step block is left
        along the shorter way out); return the keep-mask, False for particles past the outlet."""
        lo, hi = self.lower, self.upper
        keep = np.empty(positions.shape[0], dtype=bool)
        clip_out_of_step(positions, margin, lo[0] + margin, hi[1] - margin, self.step_height, hi[0] - margin, keep)
        return keep

    def wall_particles(self, spacing: float) -> WallParticles:
        """One layer of wall particles at ``spacing`` on every wall and on the inlet (with the inflow)."""

        def segment(start: tuple[float, float], end: tuple[float, float]) -> np.ndarray:
            length = math.hypot(end[0] - start[0], end[1] - start[1])
            count = max(1, round(length / spacing))
            s = (np.arange(count) + 0.5) / count
            return np.c_[start[0] + s * (end[0] - start[0]), start[1] + s * (end[1] - start[1])]

        (x0, _), (x1, top) = self.lower, self.upper
        step = self.step_height
        walls = [segment((x0, top), (x1, top)), segment((x0, step), (0.0, step)), segment((0.0, 0.0), (0.0, step)),
                 segment((0.0, 0.0), (x1, 0.0)),
                 np.array([[x0, step], [x0, top], [0.0, step], [0.0, 0.0], [x1, 0.0], [x1, top]])]
        inlet = segment((x0, step), (x0, top))
        outlet = segment((x1, 0.0), (x1, top))
        positions = np.concatenate([*walls, inlet, outlet])
        velocities = np.zeros_like(positions)
        first = positions.shape[0] - inlet.shape[0] - outlet.shape[0]
        velocities[first:first + inlet.shape[0], 0] = self.inflow(inlet[:, 1])
        return WallParticles(positions=positions, velocities=velocities)

    def outlet_particles(self, walls: WallParticles) -> np.ndarray:
        """Indices of the outlet particles of :meth:`wall_particles` (the last layer, ``x = L_d``)."""
        return np.flatnonzero((walls.positions[:, 0] == self.upper[0]) & (walls.positions[:, 1] > 0.0)
                              & (walls.positions[:, 1] < self.height))

    def update_outlet(self, walls: WallParticles, u_face: np.ndarray, v_face: np.ndarray) -> None:
        """Outlet particles take the outflow velocity ``(u(L_d, y), 0)`` of the projected face field
        (linear in y between face centres; in place)."""
        index = self.outlet_particles(walls)
        mesh_y = (np.arange(u_face.shape[1]) + 0.5) * (self.height / u_face.shape[1])
        walls.velocities[index, 0] = np.interp(walls.positions[index, 1], mesh_y, u_face[-1])
        walls.velocities[index, 1] = 0.0

    def inflow_faces(self, mesh: PressureMesh) -> np.ndarray:
        """x-face array with the inflow on the inlet faces and zero elsewhere."""
        closed_u = np.zeros((mesh.nx + 1, mesh.ny))
        closed_u[0] = self.inflow(mesh.y_centres())
        return closed_u


def zero_gradient_outflow(u_face: np.ndarray, dy: float) -> None:
    """Outlet faces ``u[-1] = u[-2]``, rescaled so the outflow equals the inflow ``sum u[0] dy`` (in place).

    With no outflow to rescale (the fluid at rest at ``t = 0``) the outflow is uniform.
    """
    inflow = float(u_face[0].sum() * dy)
    u_face[-1] = u_face[-2]
    outflow = float(u_face[-1].sum() * dy)
    if abs(outflow) > 1e-12 * max(abs(inflow), 1e-300):
        u_face[-1] *= inflow / outflow
    else:
        u_face[-1] = inflow / (u_face.shape[1] * dy)


def outflow_rescaling_factor(u_face: np.ndarray) -> float:
    """The factor :func:`zero_gradient_outflow` multiplies the outlet faces by: the inflow ``sum u[0]``
    over the zero-gradient outflow ``sum u[-2]`` (equal cells); ``1`` when the face field before the
    pressure step already carries the inflow out (mass conservation before the rescaling)."""
    outflow = float(np.sum(u_face[-2]))
    return float(np.sum(u_face[0])) / outflow if outflow != 0.0 else math.nan


def _first_negative_run(u: np.ndarray, x: np.ndarray) -> tuple[float, float] | None:
    """``(start, end)`` of the first run of ``u < 0`` along ``x`` by linear interpolation; ``end = nan``
    when the run reaches the last point; None without negative values."""
    negative = np.flatnonzero(u < 0.0)
    if negative.size == 0:
        return None
    k0 = int(negative[0])
    start = x[k0] if k0 == 0 else x[k0 - 1] + (x[k0] - x[k0 - 1]) * u[k0 - 1] / (u[k0 - 1] - u[k0])
    after = np.flatnonzero(u[k0:] >= 0.0)
    if after.size == 0:
        return float(start), math.nan
    k1 = k0 + int(after[0])
    end = x[k1 - 1] + (x[k1] - x[k1 - 1]) * (-u[k1 - 1]) / (u[k1] - u[k1 - 1])
    return float(start), float(end)


@dataclass(frozen=True)
class Separation:
    """Reattachment ``x1/S`` on the lower wall and the upper-wall separated region ``x4/S .. x5/S``
    (nan where absent; ``x1`` is nan when the recirculation reaches the outlet)."""

    x1: float
    x4: float
    x5: float


def separation_lengths(mesh: PressureMesh, u_face: np.ndarray, step_height: float) -> Separation:
    """Lengths of :class:`Separation` from the near-wall x-faces behind the step (``x > 0``), over ``S``."""
    if u_face.shape != (mesh.nx + 1, mesh.ny):
        raise InvalidArgumentError(f"u_face has shape {u_face.shape}, expected {(mesh.nx + 1, mesh.ny)}")
    x = mesh.x_faces()
    behind = x > 1e-12
    lower = _first_negative_run(u_face[behind, 0], x[behind])
    upper = _first_negative_run(u_face[behind, -1], x[behind])
    x1 = math.nan if lower is None else lower[1]
    x4, x5 = (math.nan, math.nan) if upper is None else upper
    return Separation(x1=x1 / step_height, x4=x4 / step_height, x5=x5 / step_height)


def particle_separation_lengths(stepper: Stepper, state: State, step_height: float,
                                method: str = "quadratic") -> Separation:
    """:func:`separation_lengths` with the two near-wall rows (``y = dy/2`` and ``H - dy/2``, the
    x-face abscissae behind the step) sampled from the particles by ``method``
    (:meth:`Stepper.sample`) instead of taken from the face field. The outlet faces keep the face
    field's value: they are set by the outflow condition, and a fit there would be one-sided."""
    mesh = stepper.problem.mesh
    x = mesh.x_faces()
    behind = np.flatnonzero((x > 1e-12) & (x < mesh.upper[0] - 1e-12))
    rows = np.array(state.u_face, dtype=float, copy=True)
    heights = (mesh.lower[1] + 0.5 * mesh.dy, mesh.upper[1] - 0.5 * mesh.dy)
    points = np.concatenate([np.c_[x[behind], np.full(behind.size, y)] for y in heights])
    sampled = stepper.sample(points, state.positions, state.velocities, method)[:, 0]
    rows[behind, 0], rows[behind, -1] = sampled[:behind.size], sampled[behind.size:]
    return separation_lengths(mesh, rows, step_height)


@dataclass(frozen=True)
class StepCase:
    """Physical and particle parameters of the step (stored in checkpoints to rebuild the case)."""

    reynolds: float
    inlet_cells: int = 17
    upstream: float = 2.0
    downstream: float = 20.0
    particles_per_cell: int = 1
    support: float = 3.1
    jitter: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_real("reynolds", self.reynolds, low=0.0, low_open=True)
        check_integer("inlet_cells", self.inlet_cells, minimum=4, maximum=256)
        check_integer("particles_per_cell", self.particles_per_cell, minimum=1, maximum=8)
        check_real("support", self.support, low=1.5, high=6.0)
        check_real("jitter", self.jitter, low=0.0, high=1.0, high_open=True)
        check_integer("seed", self.seed, minimum=0)
        self.geometry()

    def geometry(self) -> StepGeometry:
        return StepGeometry(self.inlet_cells, 0, self.upstream, self.downstream)

    @property
    def viscosity(self) -> float:
        """``nu = U_b 2h / Re``."""
        return 2.0 * BULK_VELOCITY / self.reynolds


def problem(case: StepCase) -> Problem:
    """The mesh, wall and inlet particles, and the outflow, fluid-region and monitor strategies of ``case``."""
    geometry = case.geometry()
    mesh = geometry.mesh()
    spacing = geometry.cell / case.particles_per_cell

    def monitor(mesh_: PressureMesh, u_face: np.ndarray) -> float:
        return separation_lengths(mesh_, u_face, geometry.step_height).x1

    return Problem(mesh=mesh, walls=geometry.wall_particles(spacing), closed_u=geometry.inflow_faces(mesh),
                   closed_v=np.zeros((mesh.nx, mesh.ny + 1)), viscosity=case.viscosity, spacing=spacing,
                   support=case.support, velocity_scale=1.5 * BULK_VELOCITY, constrain=geometry.constrain,
                   outflow=lambda u_face: zero_gradient_outflow(u_face, mesh.dy),
                   fillable=lambda points: geometry.in_fluid(points), monitor=monitor,
                   update_walls=geometry.update_outlet)


def initial_state(case: StepCase) -> State:
    """Fluid at rest on the particle lattice of the fluid region (each particle moved within its lattice
    cell by ``jitter`` spacings with the explicit ``seed``, :func:`~partflow.mppm.particles.seed_lattice`)."""
    geometry = case.geometry()
    mesh = geometry.mesh()
    per = case.particles_per_cell
    positions = seed_lattice(geometry.lower, geometry.upper, (mesh.nx * per, mesh.ny * per), case.jitter, case.seed)
    positions = positions[geometry.in_fluid(positions)]
    return State(positions=positions, velocities=np.zeros_like(positions), u_face=geometry.inflow_faces(mesh),
                 v_face=np.zeros((mesh.nx, mesh.ny + 1)), pressure=np.zeros((mesh.nx, mesh.ny)))


def particle_count_balance(case: StepCase, state: State) -> int:
    """``N(t) - N(0) - (added - removed - left)``: particles in the cloud against the management totals of
    :class:`State` (holes refilled, the inflow included; close pairs and crowded cells removed; left
    through the outlet). Zero when every particle that enters or leaves the cloud is counted."""
    return int(state.positions.shape[0] - initial_state(case).positions.shape[0]
               - (state.added - state.removed - state.left))


def interpolated_faces(stepper: Stepper, state: State) -> tuple[np.ndarray, np.ndarray]:
    """The face field the face interpolation gives for the particles of ``state`` (wall and outlet
    particles included), before any outflow condition or pressure step: the field whose outlet
    :func:`outflow_rescaling_factor` measures (a step applies it to ``r*, u*``; this replays it on the
    cloud at the end of the last step)."""
    problem = stepper.problem
    walls = problem.walls
    return face_velocities(problem.mesh, np.concatenate([state.positions, walls.positions]),
                           np.concatenate([state.velocities, walls.velocities]), problem.influence_radius,
                           problem.closed_u, problem.closed_v, stepper.settings.face_interpolation)


def setup(case: StepCase, settings: Settings) -> tuple[Stepper, State]:
    """Stepper and initial state of the step ``case`` with ``settings``."""
    return Stepper(problem(case), settings), initial_state(case)


def run_case(case: StepCase, settings: Settings, t_end: float, directory: str | Path | None = None, *,
             checkpoint_every: int = 1000, callback: Callback | None = None,
             start: str | Path | None = None) -> tuple[Stepper, State]:
    """Run ``case`` to ``t_end`` with checkpoints and resume in ``directory``
    (:func:`~partflow.mppm.controller.run_resumable`; ``start``: continue a shorter run)."""
    stepper, state = setup(case, settings)
    state = run_resumable(stepper, state, asdict(case), t_end, directory, checkpoint_every=checkpoint_every,
                          callback=callback, start=start)
    return stepper, state
