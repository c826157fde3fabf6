"""MPPM: moving particles with an embedded pressure mesh (seed slides "Projection method" to "Velocity Diffusion").

Velocity particles move with the flow (no convection term); a Cartesian pressure mesh enforces
continuity by the projection method. Modules: :mod:`mesh` (pressure mesh, blocked cells),
:mod:`pressure` (five-point equation, set up once per mesh), :mod:`interpolation` (particle -> face,
bilinear pressure gradient -> particle), :mod:`walls`, :mod:`particles` (seeding, management),
:mod:`time_stepping`, :mod:`solver` (one step), :mod:`controller` (a run: time loop, checkpoints,
resume), :mod:`cavity` (the lid-driven cavity case), :mod:`step` (the backward-facing step) and
:mod:`diagnostics`.
"""

from partflow.mppm.cavity import CavityCase, run_case, setup
from partflow.mppm.controller import load_state, run, save_state
from partflow.mppm.mesh import PressureMesh
from partflow.mppm.pressure import PressureSolver
from partflow.mppm.solver import Problem, Settings, State, Stepper

__all__ = ["CavityCase", "PressureMesh", "PressureSolver", "Problem", "Settings", "State", "Stepper", "load_state",
           "run", "run_case", "save_state", "setup"]
