"""The runs of the pure-convection study (``convection``): particle paths at several time steps, and the
particles beside the MUSCL finite-volume advection on one mesh. Set-up and checks: ``convection``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.special import ellipk

from partflow.exact.convection import (
    cell_averages,
    rotated,
    slotted_disk,
    smith_hutton_exit,
    smith_hutton_field,
    smith_hutton_inlet,
    smith_hutton_outlet,
)
from partflow.fv.advection2d import MUSCLAdvection
from partflow.transport import Box, Cloud, Exits, ParticleTransport, smith_hutton, solid_body_rotation

UNIT_SQUARE = Box(0.0, 1.0, 0.0, 1.0)
SMITH_HUTTON_BOX = Box(-1.0, 1.0, 0.0, 1.0)
SMITH_HUTTON_BOUNDS = (-1.0, 1.0, 0.0, 1.0)
#: Courant number max(|u|/dx + |v|/dy) dt of the FV runs; the particles of the same-mesh runs take the same dt.
COURANT = 0.4
#: The FV Smith-Hutton runs start from the exact steady field and run to this time (see ``convection``).
SMITH_HUTTON_T = 2.5
#: Sub-samples per cell side of the exact slotted-disk cell averages: 2048 samples across the square.
DISK_SAMPLES_ACROSS = 2048
#: A Smith-Hutton exit counts as at the outlet when it lies this close to the line y = 0 (the bisection stops a
#: leaving particle at most dt 2^-60 |v| beyond the boundary).
_WALL_ROUNDING = 1e-12


def _bookkeeping(cloud: Cloud, exits: Exits, initial) -> float:
    """max |phi_p - phi_0(start point of p)| over the particles still inside and those that left."""
    both = cloud.joined(exits.cloud)
    if len(both) == 0:
        return 0.0
    return float(np.max(np.abs(both.phi - initial(both.x_start, both.y_start))))


def disk_particles(cells: int, per_side: int) -> tuple[np.ndarray, np.ndarray]:
    """Sub-cell centres (``per_side`` per cell side of a ``cells^2`` mesh of the unit square) inside the disk
    r < 0.5 about (0.5, 0.5), which every rotating path keeps to."""
    n = cells * per_side
    s = (np.arange(n) + 0.5) / n
    x, y = np.meshgrid(s, s)
    inside = (x - 0.5) ** 2 + (y - 0.5) ** 2 < 0.25
    return x[inside], y[inside]


def rotation_turn(integrator: str, steps: int, x: np.ndarray, y: np.ndarray, initial=slotted_disk
                  ) -> dict[str, float]:
    """One turn of the particles at ``(x, y)`` carrying ``initial`` in ``steps`` steps: max position error
    and bookkeeping."""
    transport = ParticleTransport(solid_body_rotation(), UNIT_SQUARE, integrator, 1.0 / steps)
    cloud, exits = transport.advance(Cloud.at(x, y, initial), steps)
    error = np.hypot(cloud.x - cloud.x_start, cloud.y - cloud.y_start)
    # a whole turn cannot tell a field that turns twice as fast, or the other way, from the right one:
    # the same particles after a quarter of the steps, against the exact rotation by that angle
    quarter = steps // 4
    part, _ = transport.advance(Cloud.at(x, y, initial), quarter)
    exact_x, exact_y = rotated(part.x_start, part.y_start, 2.0 * np.pi * quarter / steps)
    partial = np.hypot(part.x - exact_x, part.y - exact_y)
    return {"position error": float(error.max()) if error.size else float("nan"),
            "quarter-turn error": float(partial.max()) if partial.size else float("nan"), "exits": len(exits.cloud),
            "bookkeeping": _bookkeeping(cloud, exits, initial), "cloud": cloud}


def smith_hutton_inlet_points(count: int) -> np.ndarray:
    """Midpoints of ``count`` equal parts of the inlet -1 <= x <= 0."""
    return -1.0 + (np.arange(count) + 0.5) / count


def smith_hutton_paths(integrator: str, dt: float, x_inlet: np.ndarray) -> dict[str, object]:
    """Trace particles from the inlet points until every one has left: exit-point, exit-time and value errors."""
    transport = ParticleTransport(smith_hutton(), SMITH_HUTTON_BOX, integrator, dt)
    start = Cloud.at(x_inlet, np.zeros_like(x_inlet), lambda x, y: smith_hutton_inlet(x))
    # the slowest path, from the inlet point closest to the corner, takes K(x0^2) < 10 for x0^2 < 1 - 1e-6
    cloud, exits = transport.advance(start, int(np.ceil(10.0 / dt)))
    left = exits.cloud
    at_outlet = (np.abs(left.y) <= _WALL_ROUNDING) & (left.x >= 0.0)
    order = np.argsort(left.x_start)
    exit_error = np.abs(left.x - smith_hutton_exit(left.x_start))
    time_error = np.abs(exits.time - ellipk(left.x_start**2))
    value_error = np.abs(left.phi - smith_hutton_outlet(left.x))
    return {"exit error": float(exit_error.max()), "time error": float(time_error.max()),
            "value error": value_error[order], "x exit": left.x[order], "phi": left.phi[order],
            "not at the outlet": int(len(cloud) + np.count_nonzero(~at_outlet)),
            "bookkeeping": _bookkeeping(cloud, exits, lambda x, y: smith_hutton_inlet(x))}


def path_sweep(run, integrators: dict[str, tuple[float, ...]], columns: tuple[str, ...]) -> pd.DataFrame:
    """One row per (integrator, step): ``run(integrator, step)``'s ``columns`` and its bookkeeping figure."""
    rows = []
    for name, steps in integrators.items():
        for step in steps:
            out = run(name, step)
            rows.append({"integrator": name, "dt": step, **{c: out[c] for c in columns},
                         "bookkeeping": out["bookkeeping"]})
    return pd.DataFrame(rows)


@dataclass
class SameMesh:
    """One mesh: FV and particle errors, and what the figures show."""

    row: dict[str, float]
    fv: np.ndarray
    particles: Cloud | None = None
    outlet: dict[str, np.ndarray] | None = None


def rotation_fv(cells: int, initial=slotted_disk, limiter: str = "van_leer"):
    """MUSCL on ``cells^2`` for one turn of ``initial`` from its exact cell averages (:data:`DISK_SAMPLES_ACROSS`
    midpoint samples across the square): the run, the exact cell averages and the L1 error."""
    fv = MUSCLAdvection(solid_body_rotation(), (0.0, 1.0, 0.0, 1.0), cells, cells,
                        inflow=lambda x, y: np.zeros_like(x), limiter=limiter)
    exact = cell_averages(initial, (0.0, 1.0, 0.0, 1.0), cells, cells, max(1, DISK_SAMPLES_ACROSS // cells))
    run = fv.run(exact, 1.0, COURANT)
    return run, exact, float(np.abs(run.phi - exact).sum()) / cells**2


def rotation_same_mesh(cells: int, per_side: int, integrator: str, initial=slotted_disk) -> SameMesh:
    """One turn of ``initial`` (the slotted disk or the smooth bump) on ``cells^2``: MUSCL (van Leer) and the
    particles at the FV's dt, L1 field errors."""
    run, _, fv_l1 = rotation_fv(cells, initial)
    x, y = disk_particles(cells, per_side)
    turn = rotation_turn(integrator, run.steps, x, y, initial)
    cloud = turn["cloud"]
    area = 1.0 / (cells * per_side) ** 2
    particle_l1 = float(np.abs(cloud.phi - initial(cloud.x, cloud.y)).sum() * area)
    row = {"N": cells, "dt": run.dt, "steps": run.steps, "FV L1": fv_l1, "particle L1": particle_l1,
           "particle position error": turn["position error"], "particles": len(cloud),
           "bookkeeping": turn["bookkeeping"]}
    return SameMesh(row, run.phi, particles=cloud)


def smith_hutton_same_mesh(cells: int, per_face: int, integrator: str) -> SameMesh:
    """Smith-Hutton on ``2 cells x cells``: the FV steady outlet profile and field, and the particles traced
    from ``per_face`` points per inlet face at the FV's dt; L1 errors of the outlet profile."""
    field = smith_hutton()

    def inflow(x, y):
        return np.where(x <= 0.0, smith_hutton_inlet(np.minimum(x, 0.0)), 0.0)

    fv = MUSCLAdvection(field, SMITH_HUTTON_BOUNDS, 2 * cells, cells, inflow=inflow)
    exact = cell_averages(smith_hutton_field, SMITH_HUTTON_BOUNDS, 2 * cells, cells, 8)
    dt, steps = fv.time_step(COURANT, SMITH_HUTTON_T)
    early = int(round(0.8 * steps))
    first = fv.run(exact, early * dt, COURANT)
    outlet = fv.x_centres > 0.0

    def outlet_l1(phi: np.ndarray) -> float:
        face = fv.boundary_face_values(phi, "bottom")[outlet]
        return float(np.abs(face - smith_hutton_outlet(fv.x_centres[outlet])).sum()) / cells

    second = fv.run(first.phi, (steps - early) * dt, COURANT)
    fv_outlet = outlet_l1(second.phi)
    paths = smith_hutton_paths(integrator, dt, smith_hutton_inlet_points(per_face * cells))
    particle_outlet = float(np.sum(paths["value error"]) / (per_face * cells))
    row = {"N": cells, "dt": dt, "steps": steps, "FV outlet L1": fv_outlet, "particle outlet L1": particle_outlet,
           "FV field L1": float(np.abs(second.phi - exact).sum()) / cells**2,
           "FV outlet L1 change, last 20 % of t": abs(fv_outlet - outlet_l1(first.phi)) / fv_outlet,
           "particle exit error": paths["exit error"], "not at the outlet": paths["not at the outlet"],
           "bookkeeping": paths["bookkeeping"]}
    face = fv.boundary_face_values(second.phi, "bottom")[outlet]
    return SameMesh(row, second.phi, outlet={"x": fv.x_centres[outlet], "FV": face, "x exit": paths["x exit"],
                                              "particles": paths["phi"]})
