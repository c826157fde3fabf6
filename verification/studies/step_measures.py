"""Measured checks of the backward-facing-step runs (quantities the code does not impose) and the
grid convergence of the FV reattachment length (Celik et al. 2008), for the studies in
``partflow.verification.studies.step`` and ``partflow.verification.studies.step_fv``.

Each band is set from theory or from a stated criterion before the run; the reason is the check's ``why``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from partflow.convergence import GridConvergence, grid_convergence_index
from partflow.errors import InvalidArgumentError
from partflow.fv.step import FVStepResult
from partflow.mppm.diagnostics import region_density, reversed_flow_cells
from partflow.mppm.solver import State, Stepper
from partflow.mppm.step import StepCase, interpolated_faces, outflow_rescaling_factor, particle_count_balance
from partflow.verification.framework import Check, observation
from partflow.verification.studies.step_common import PARTICLES, fv_run, geometry

#: Moffatt's (1964) leading exponent of Stokes flow in the re-entrant 270-degree corner of the step
#: (velocity ~ r^lambda): the corner singularity pollutes the whole solution at the rate h^(2 lambda).
MOFFATT_EXPONENT = 0.5445
#: Asymptotic order of x1 measured as the zero of u at the first face row y = dy/2 (see ORDER_WHY).
X1_ORDER = 1.0
ORDER_ALLOWANCE = 0.5
ORDER_WHY = (f"theory, stated before the run: the scheme is second order, but x1 is the zero of u at the first "
             "row of x-faces, y = dy/2, and near the wall u(x, dy/2) = tau(x) dy/2 + u_yy (dy/2)^2/2 with "
             "u_yy = (dp/dx)/nu != 0 at reattachment (pressure recovery), so the sampled zero is offset from the "
             f"wall-shear zero by O(dy): order {X1_ORDER:g}, with the corner's pollution h^(2 lambda) = "
             f"h^{2 * MOFFATT_EXPONENT:.2f} (Moffatt's lambda = {MOFFATT_EXPONENT} for the 270-degree corner) and "
             f"the O(h^2) scheme error beside it; +-{ORDER_ALLOWANCE:g} for meshes near, not in, the asymptotic range")
#: The outlet-length test's criterion (a 1 % change of x1): the MPPM rescaling may not exceed it.
OUTFLOW_RESCALING_BAND = 0.01
#: Reason of the round-off band of :func:`divergence_check`.
DIVERGENCE_WHY = ("the projection is a direct solve: each cell's net outflow vanishes to round-off, machine epsilon "
                  "times the condition number of the five-point Neumann Laplacian (at most (nx + ny)^2 on this mesh) "
                  "times the flux scale max|u| dy; a wrong pressure solve or correction leaves O(dt) residuals, "
                  "orders above it")


def divergence_check(study: str, label: str, mesh, u_face: np.ndarray, v_face: np.ndarray) -> Check:
    """max |net outflow| of the projected face field's cells against the round-off of a direct solve."""
    divergence = float(np.abs(mesh.divergence(u_face, v_face)).max())
    bound = np.finfo(float).eps * (mesh.nx + mesh.ny) ** 2 * float(np.abs(u_face).max()) * mesh.dy
    return Check(study, f"{label}: max |net outflow of a cell| of the final projected face field", divergence,
                 0.0, bound, DIVERGENCE_WHY)


def fv_mass_balance_check(study: str, label: str, result: FVStepResult) -> tuple[Check, float]:
    """``|Q_out - Q_in| / Q_in`` of the final FV face field. Measured, not imposed: the FV step's pressure
    outlet (:mod:`partflow.fv.step`) rescales nothing, so the outflow is what the projection leaves; the
    cells' net outflows telescope to ``Q_out - Q_in``, so the balance holds to the cells' round-off."""
    mesh = result.mesh
    inflow, outflow = float(np.sum(result.u_face[0])) * mesh.dy, float(np.sum(result.u_face[-1])) * mesh.dy
    imbalance = abs(outflow - inflow) / inflow
    cell_bound = np.finfo(float).eps * (mesh.nx + mesh.ny) ** 2 * float(np.abs(result.u_face).max()) * mesh.dy
    bound = float(mesh.fluid.sum()) * cell_bound / inflow
    return Check(study, f"{label}: |outflow - inflow| / inflow of the final field", imbalance, 0.0, bound,
                 "measured: the pressure outlet imposes no outflow; the projection's cell balances telescope to "
                 "the global one, so it holds to the sum of their round-off (fluid cells x the per-cell bound of "
                 "the divergence check); a leaking wall, inlet or outlet face breaks it by O(1)"), imbalance


def mppm_measures(study: str, label: str, case: StepCase, stepper: Stepper, state: State
                  ) -> tuple[list[Check], dict[str, float]]:
    """Measured checks of one MPPM step run and the table columns that report them."""
    mesh = stepper.problem.mesh
    balance = particle_count_balance(case, state)
    factor = outflow_rescaling_factor(interpolated_faces(stepper, state)[0])
    density = region_density(mesh, state.positions, reversed_flow_cells(mesh, state.u_face))
    history = state.history_array()
    fluid_area = float(mesh.fluid.sum()) * mesh.dx * mesh.dy
    inflow = float(state.u_face[0].sum()) * mesh.dy
    carried = float(history[:, PARTICLES].mean()) / fluid_area * inflow * state.time if len(history) else math.nan
    outlet_ratio = state.left / carried if carried > 0 else math.nan
    checks = [
        Check(study, f"{label}: particle-count balance N(t) - N(0) - (added - removed - left)", balance, 0.0, 0.0,
              "exact bookkeeping: every particle injected (a hole refilled, the inflow included) or removed (a "
              "close pair merged, a crowded cell thinned, a particle past the outlet) is counted"),
        divergence_check(study, label, mesh, state.u_face, state.v_face),
        Check(study, f"{label}: |outflow rescaling factor - 1| (face interpolation of the end cloud)",
              abs(factor - 1.0), 0.0, OUTFLOW_RESCALING_BAND,
              "mass conservation before the rescaling: the interpolated faces' zero-gradient outflow against the "
              "inflow, on the particles at the end of the run (a step applies the same interpolation to r*, u*); "
              f"a rescaling above {OUTFLOW_RESCALING_BAND:.0%} would change the outflow by more than the "
              "outlet-length test accepts for x1"),
        Check(study, f"{label}: particles per cell in the recirculation / in the whole fluid", density.ratio,
              1.0 - density.half_width, 1.0 + density.half_width,
              f"the flow is incompressible, so a closed recirculation keeps the cloud's mean density: a band of "
              f"three standard errors of the mean of its {density.cells} cells (cells under the dividing streamline "
              "psi = 0 of the projected faces) with the whole fluid's per-cell spread; particles that pile up in or "
              "drain from the vortex leave it"),
        observation(study, f"{label}: particles removed at the outlet / (mean density x inflow x t)", outlet_ratio,
                    "no band from theory: 1 if the outlet removed only what the flow carries out; the lattice cells "
                    "of the last column are refilled at their centres, on the removal line 0.5 h_p before the "
                    "outlet, so refilled particles leave again at the next step and the ratio measures that churn"),
    ]
    row = {"count balance": balance, "outflow factor - 1": factor - 1.0,
           "recirc. cells": density.cells, "recirc. density ratio": density.ratio,
           "outlet removals / carried": outlet_ratio}
    return checks, row


@dataclass(frozen=True)
class FVConvergence:
    """x1/S on three meshes of one geometry (coarse to fine), with the GCI (None when it is undefined:
    ``note`` says why)."""

    meshes: tuple[int, ...]
    step_cells: tuple[int, ...]
    x1: tuple[float, ...]
    gci: GridConvergence | None
    note: str

    @property
    def extrapolated(self) -> float:
        return self.gci.extrapolated if self.gci else math.nan

    @property
    def band(self) -> float:
        """GCI_fine as a fraction (NaN without a GCI)."""
        return self.gci.gci_fine if self.gci else math.nan


def step_cells_for(meshes: tuple[int, ...]) -> tuple[int, ...]:
    """Cells across the step on each mesh so that ``S/h`` is that of the coarsest mesh's default."""
    coarse = meshes[0]
    cells = geometry(coarse).step_cells
    if any((n * cells) % coarse for n in meshes):
        raise InvalidArgumentError(f"meshes {meshes} must be multiples of {coarse} to keep S/h = {cells}/{coarse}")
    return tuple(n * cells // coarse for n in meshes)


def fv_convergence(root: str, meshes: tuple[int, int, int], re: float, t_end: float) -> FVConvergence:
    """The FV runs on ``meshes`` (coarse to fine, one S/h) to ``t_end`` and their GCI on x1/S
    (:func:`partflow.convergence.grid_convergence_index`, ``h = 1/n_h``)."""
    cells = step_cells_for(meshes)
    x1 = tuple(fv_run(root, n, re, t_end=t_end, step_cells=s).separation.x1 for n, s in zip(meshes, cells,
                                                                                             strict=True))
    try:
        gci = grid_convergence_index(tuple(1.0 / n for n in reversed(meshes)), tuple(reversed(x1)))
        note = ""
    except InvalidArgumentError as error:
        gci, note = None, str(error)
    return FVConvergence(meshes=tuple(meshes), step_cells=cells, x1=x1, gci=gci, note=note)


def order_check(study: str, label: str, convergence: FVConvergence) -> Check:
    """The FV observed order of x1/S against the theory of :data:`ORDER_WHY`."""
    order = convergence.gci.order if convergence.gci else math.nan
    return Check(study, f"{label}: observed order of x1/S (Celik et al. 2008, n_h = "
                 f"{', '.join(map(str, convergence.meshes))})", order, X1_ORDER - ORDER_ALLOWANCE,
                 X1_ORDER + ORDER_ALLOWANCE, ORDER_WHY + (f"; {convergence.note}" if convergence.note else ""))
