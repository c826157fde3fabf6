"""The pieces of one MPPM projection step, checked on an evolved cavity cloud (Hwang's slides "Projection
method" and "Particle motion").

Two properties of the step that the cavity's and the step's accuracy checks see only weakly:

* the pressure gradient at the particles, the bilinear shape-function gradient of the cell-centred
  pressure, is exact for a bilinear pressure ``p = a + b x + c y + d x y`` wherever its stencil lies
  inside the fluid (particles at least one cell from the walls);
* the particles move with the projected velocity: ``u^{n+1} = u* - dt grad p / rho`` and
  ``r^{n+1} = r* - dt^2 grad p / rho = r^n + dt u^{n+1}``, so one more step from the final state moves
  every particle that particle management and the wall margin leave alone to a point whose
  ``r^{n+1} - dt u^{n+1}`` is an old position. The particles are reordered after each step, so the
  old position is found by a nearest-neighbour search.
"""

from __future__ import annotations

import copy

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from partflow.mppm.interpolation import pressure_gradient_at
from partflow.verification.framework import Check, StudyContext, StudyResult, markdown_table, register
from partflow.verification.studies.cavity_common import SETUP_MPPM, mppm_plan, mppm_run, run_root

#: A back-projected position "lands on" an old one within this many particle spacings: round-off of
#: ``r + dt u`` and its inverse is ~1e-16, the position correction is dt^2 |grad p| ~ 1e-4 h_p.
MATCH_TOLERANCE = 1e-9
#: At least this fraction of the particles must land on an old position: per step only the particles
#: that management refills, merges or thins and those the wall margin clips (a few per hundred on
#: these clouds) may not.
MATCH_FRACTION = 0.9
#: Round-off band of the bilinear gradient of a bilinear pressure with coefficients of order 1.
GRADIENT_BAND = 1e-10


@register("mppm_step", report="cavity")
def study_mppm_step(ctx: StudyContext) -> StudyResult:
    """Pieces of the MPPM step on the evolved SD cavity cloud: exact pressure gradient, particle paths."""
    plan = mppm_plan(ctx)
    n, t_end = plan.meshes[0], plan.t_end(100)
    stepper, state, _ = mppm_run(run_root(ctx), 100, "sd", n, t_end)
    mesh, spacing = stepper.problem.mesh, stepper.problem.spacing
    x, y = np.meshgrid(mesh.x_centres(), mesh.y_centres(), indexing="ij")
    pressure = 1.0 + 2.0 * x - 3.0 * y + 4.0 * x * y
    points = state.positions
    inside = np.all((points > np.asarray(mesh.lower) + mesh.dx) & (points < np.asarray(mesh.upper) - mesh.dx), axis=1)
    gradient = pressure_gradient_at(mesh, pressure, points[inside])
    exact = np.c_[2.0 + 4.0 * points[inside, 1], -3.0 + 4.0 * points[inside, 0]]
    gradient_error = float(np.abs(gradient - exact).max())

    before = copy.deepcopy(state)
    after = copy.deepcopy(state)
    stepper.advance(after)
    dt = after.time - before.time
    landed = after.positions - dt * after.velocities
    distance, _ = cKDTree(before.positions).query(landed)
    fraction = float(np.mean(distance <= MATCH_TOLERANCE * spacing))
    managed = (after.added - before.added) + (after.removed - before.removed) + (after.left - before.left)
    rows = [{"mesh": f"{n}^2", "t": before.time, "particles": before.positions.shape[0],
             "particles >= 1 cell from walls": int(inside.sum()), "max |grad p - exact|": gradient_error,
             "dt of the extra step": dt, "managed in the step": managed,
             "fraction landing on an old position": fraction,
             "median landing distance / h_p": float(np.median(distance) / spacing)}]
    checks = [
        Check("mppm_step", f"bilinear pressure: max |grad p - exact| at the particles, {n}^2", gradient_error, 0.0,
              GRADIENT_BAND, "the bilinear shape-function gradient is exact for a bilinear pressure where its four "
              "cells are fluid cells (particles one cell from the walls): round-off only"),
        Check("mppm_step", f"particles moved with the projected velocity: fraction with r^(n+1) - dt u^(n+1) on an "
              f"old position, {n}^2", fraction, MATCH_FRACTION, 1.0,
              "r^(n+1) = r* - dt^2 grad p/rho = r^n + dt u^(n+1) (Hwang's slide 'Particle motion'); only particles "
              f"that management or the wall margin touched may miss (a few per hundred); a band of {MATCH_FRACTION:g}"),
    ]
    markdown = (f"Set-up: {SETUP_MPPM}; the SD cavity run at Re 100 on {n}^2 to t = {t_end:g}; a bilinear pressure "
                "p = 1 + 2x - 3y + 4xy on the cell centres, its gradient sampled at the particles at least one cell "
                "from the walls; then one more step from the final state, and for every particle after it the "
                f"distance from r - dt u to the nearest old position (matched within {MATCH_TOLERANCE:g} h_p)."
                f"\n\n{markdown_table(pd.DataFrame(rows), '{:.4g}')}\n")
    return StudyResult(name="mppm_step", report="cavity", title="MPPM step pieces on an evolved cloud",
                       markdown=markdown, checks=checks, parameters={"mesh": n, "t_end": t_end, "Re": 100})
