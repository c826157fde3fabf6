"""MPPM: moving particles with an embedded pressure mesh (Hwang's slides "Projection method" to "Velocity Diffusion").

Velocity particles move with the flow (no convection term); the Cartesian pressure mesh of
:mod:`partflow.mesh` (shared with FV) enforces continuity by the projection method.
Modules: :mod:`pressure` (five-point equation, set up once per mesh), :mod:`interpolation` (particle -> face,
bilinear pressure gradient -> particle), :mod:`walls`, :mod:`particles` (seeding, management),
:mod:`time_stepping`, :mod:`solver` (one step), :mod:`controller` (a run: time loop, checkpoints,
resume), :mod:`cavity` (the lid-driven cavity case), :mod:`step` (the backward-facing step) and
:mod:`diagnostics`.
"""

from partflow.mppm.cavity import CavityCase, run_case, setup
from partflow.mppm.controller import load_state, run, save_state
from partflow.mppm.pressure import PressureSolver
from partflow.mppm.solver import Problem, Settings, State, Stepper

__all__ = ["CavityCase", "PressureSolver", "Problem", "Settings", "State", "Stepper", "load_state",
           "run", "run_case", "save_state", "setup"]
