"""The headline figure of an MPPM run, for the line ``partflow run`` prints at its end.

* cavity (Hwang's slides "Cavity flow"): the largest deviation of the particle velocities from Ghia,
  Ghia & Shin (1982), ``max |u - u_Ghia|`` over Ghia's points on the vertical centreline ``x = 0.5``
  and ``max |v - v_Ghia|`` on the horizontal one ``y = 0.5`` (the points
  :func:`partflow.reference_tables.ghia` keeps), the particle velocities sampled there by the
  quadratic weighted least-squares interpolation (:meth:`~partflow.mppm.solver.Stepper.sample`, as
  the cavity studies do); only at the Reynolds numbers Ghia tabulates.
* step (Hwang's slides "Backward facing step flow"): the reattachment length ``x1/S`` on the lower wall
  and the upper-wall separated region ``x4/S .. x5/S`` where present
  (:func:`partflow.mppm.step.particle_separation_lengths`, Armaly et al.'s notation, ``S`` the step height).
* both: the steady residual ``max |du|/dt`` (:mod:`partflow.mppm.solver`) once it is finite (one
  ``steady_window`` of time has passed).
"""

from __future__ import annotations

import math

import numpy as np

from partflow.mppm.cavity import CavityCase
from partflow.mppm.diagnostics import profile_deviation
from partflow.mppm.solver import State, Stepper
from partflow.mppm.step import StepCase, particle_separation_lengths
from partflow.reference_tables import ghia, ghia_reynolds


def cavity_deviation(stepper: Stepper, state: State, reynolds: int) -> tuple[float, float]:
    """``(max |u - u_Ghia| on x = 0.5, max |v - v_Ghia| on y = 0.5)`` of the module docstring."""
    u_ghia, v_ghia = ghia(reynolds)
    deviations = []
    for profile, vertical in ((u_ghia, True), (v_ghia, False)):
        coords = profile.coord[profile.keep]
        half = np.full(coords.size, 0.5)
        points = np.c_[half, coords] if vertical else np.c_[coords, half]
        sampled = stepper.sample(points, state.positions, state.velocities, "quadratic")[:, 0 if vertical else 1]
        deviations.append(profile_deviation(sampled, profile.value[profile.keep])[0])
    return deviations[0], deviations[1]


def _cavity(stepper: Stepper, state: State, case: CavityCase) -> str:
    reynolds = round(case.reynolds)
    if reynolds != case.reynolds or reynolds not in ghia_reynolds():
        listed = ", ".join(map(str, ghia_reynolds()))
        return f"no reference profile at Re {case.reynolds:g} (Ghia et al. 1982 tabulate Re {listed})"
    du, dv = cavity_deviation(stepper, state, reynolds)
    return (f"deviation from Ghia et al. (1982) centreline profiles: max|u - u_Ghia| = {du:.3g} on x = 0.5, "
            f"max|v - v_Ghia| = {dv:.3g} on y = 0.5")


def _length(value: float) -> str:
    return f"{value:.3f}"


def _step(stepper: Stepper, state: State, case: StepCase) -> str:
    lengths = particle_separation_lengths(stepper, state, case.geometry().step_height)
    lower = (f"reattachment length x1/S = {_length(lengths.x1)} on the lower wall" if math.isfinite(lengths.x1)
             else "no reattachment on the lower wall (no reversed flow there, or it reaches the outlet)")
    if math.isfinite(lengths.x4):
        end = _length(lengths.x5) if math.isfinite(lengths.x5) else "the outlet"
        upper = f"upper-wall separation from x4/S = {_length(lengths.x4)} to x5/S = {end}"
    else:
        upper = "no upper-wall separation"
    return f"{lower}; {upper}"


def headline(stepper: Stepper, state: State, case: object) -> str:
    """The case's headline figure in words, then the steady residual where it is finite."""
    if isinstance(case, CavityCase):
        text = _cavity(stepper, state, case)
    elif isinstance(case, StepCase):
        text = _step(stepper, state, case)
    else:
        text = "no headline figure for this case"
    if math.isfinite(state.residual):
        text += f"; steady residual max|du|/dt = {state.residual:.3g}"
    return text
