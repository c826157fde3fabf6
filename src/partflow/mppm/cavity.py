"""Case ``cavity``: the lid-driven unit square of the seed (Hwang's slides "Lid-driven cavity", "Cavity flow").

Unit square, lid ``u = 1`` at ``y = 1``, walls at rest, ``Re = U L / nu`` (so ``nu = 1/Re``),
``rho = 1``, fluid at rest at ``t = 0``. The pressure mesh has ``cells x cells`` cells; fluid particles
start on the lattice of ``cells * particles_per_cell`` particles per side (optionally jittered with
an explicit seed); wall particles sit on the four walls at the same spacing (:mod:`walls`).
The influence radius is ``r_e = support * h_p`` (``support = 3.1`` gives about 30 neighbours).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from partflow.mesh import MIN_CELLS, PressureMesh
from partflow.mppm.controller import run_resumable
from partflow.mppm.particles import seed_lattice
from partflow.mppm.solver import Callback, Problem, Settings, State, Stepper
from partflow.mppm.walls import box_wall_particles
from partflow.validation import check_integer, check_real

LID_VELOCITY = 1.0


@dataclass(frozen=True)
class CavityCase:
    """Physical and particle parameters of the cavity (stored in checkpoints to rebuild the case)."""

    reynolds: float
    cells: int
    particles_per_cell: int = 1
    support: float = 3.1
    jitter: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_real("reynolds", self.reynolds, low=0.0, low_open=True)
        check_integer("cells", self.cells, minimum=MIN_CELLS)
        check_integer("particles_per_cell", self.particles_per_cell, minimum=1, maximum=8)
        check_real("support", self.support, low=1.5, high=6.0)
        check_real("jitter", self.jitter, low=0.0, high=1.0, high_open=True)
        check_integer("seed", self.seed, minimum=0)


def problem(case: CavityCase) -> Problem:
    """The mesh, wall particles and closed-face velocities of ``case``."""
    mesh = PressureMesh(case.cells, case.cells)
    per_side = case.cells * case.particles_per_cell
    walls = box_wall_particles(mesh.lower, mesh.upper, (per_side, per_side), LID_VELOCITY)
    # Every closed face of the box is a wall with zero normal velocity (the lid moves tangentially).
    closed_u = np.zeros((mesh.nx + 1, mesh.ny))
    closed_v = np.zeros((mesh.nx, mesh.ny + 1))
    return Problem(mesh=mesh, walls=walls, closed_u=closed_u, closed_v=closed_v, viscosity=1.0 / case.reynolds,
                   spacing=1.0 / per_side, support=case.support, velocity_scale=LID_VELOCITY)


def initial_state(case: CavityCase) -> State:
    """Fluid at rest on the (jittered) lattice."""
    per_side = case.cells * case.particles_per_cell
    positions = seed_lattice((0.0, 0.0), (1.0, 1.0), (per_side, per_side), case.jitter, case.seed)
    n = case.cells
    return State(positions=positions, velocities=np.zeros_like(positions), u_face=np.zeros((n + 1, n)),
                 v_face=np.zeros((n, n + 1)), pressure=np.zeros((n, n)))


def setup(case: CavityCase, settings: Settings) -> tuple[Stepper, State]:
    """Stepper and initial state of the cavity ``case`` with ``settings``."""
    return Stepper(problem(case), settings), initial_state(case)


def run_case(case: CavityCase, settings: Settings, t_end: float, directory: str | Path | None = None, *,
             checkpoint_every: int = 1000, callback: Callback | None = None,
             start: str | Path | None = None) -> tuple[Stepper, State]:
    """Run ``case`` to ``t_end``; with ``directory``, checkpoint to ``directory/checkpoint.npz`` and
    resume from it when it holds the same case and settings (:func:`~partflow.mppm.controller.run_resumable`)."""
    stepper, state = setup(case, settings)
    state = run_resumable(stepper, state, asdict(case), t_end, directory, checkpoint_every=checkpoint_every,
                          callback=callback, start=start)
    return stepper, state
