"""PyClaw beside partflow on the Burgers step (``nox -s peers``; needs Clawpack, built with gfortran).

Problem (the seed's "Burger's Equation (1)", case ``step`` of partflow.cases.cpm_scalar): u_t + (u^2/2)_x = 0
on [-1, 1], u0 = 1 for x < -0.5 and 0.5 otherwise, t = 0.5; exact shock at x = -0.5 + 0.75 t.
PyClaw: ClawSolver1D with the compiled Burgers Riemann solver (riemann.burgers_1D), second order
with the Van Leer limiter, extrapolation boundaries, CFL 0.8. L1 of a finite-volume result is the
sum of |u - u_exact| at the cell centres times the cell width (PyClaw and partflow alike); CPM's is
the mean of |u - u_exact| of its interpolant on 20 000 midpoints times the length. Time: wall time of
the solve after a warm-up run of each solver, on one thread.

Usage: python benchmarks/peers_pyclaw.py reports/peers.md
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from partflow.cases.cpm_scalar import run_scalar_case
from partflow.exact import burgers_riemann

CELLS = (100, 200, 400, 800, 1600)
T_END = 0.5


def pyclaw_burgers_step(cells: int) -> tuple[float, float]:
    """(L1 error, wall seconds) of PyClaw on the Burgers step with ``cells`` cells."""
    from clawpack import pyclaw, riemann

    solver = pyclaw.ClawSolver1D(riemann.burgers_1D)
    solver.limiters = pyclaw.limiters.tvd.vanleer
    solver.order = 2
    solver.cfl_desired = 0.8
    solver.cfl_max = 0.9
    solver.bc_lower[0] = pyclaw.BC.extrap
    solver.bc_upper[0] = pyclaw.BC.extrap
    domain = pyclaw.Domain(pyclaw.Dimension(-1.0, 1.0, cells, name="x"))
    state = pyclaw.State(domain, 1)
    state.problem_data["efix"] = True
    x = state.grid.x.centers
    state.q[0, :] = np.where(x < -0.5, 1.0, 0.5)
    claw = pyclaw.Controller()
    claw.solution = pyclaw.Solution(state, domain)
    claw.solver = solver
    claw.tfinal = T_END
    claw.num_output_times = 1
    claw.keep_copy = True
    claw.output_format = None
    claw.verbosity = 0
    start = time.perf_counter()
    claw.run()
    seconds = time.perf_counter() - start
    u = claw.frames[-1].state.q[0, :]
    exact = burgers_riemann(x, T_END, u_left=1.0, u_right=0.5, x0=-0.5)
    return float(np.sum(np.abs(u - exact)) * (2.0 / cells)), seconds


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    pyclaw_burgers_step(CELLS[0])
    run_scalar_case("step", "vanleer", CELLS[0])
    run_scalar_case("step", "cpm", 9)
    rows = []
    for n in CELLS:
        l1, seconds = pyclaw_burgers_step(n)
        rows.append(("PyClaw (Van Leer limiter)", n, l1, seconds))
        ours = run_scalar_case("step", "vanleer", n)
        rows.append(("partflow Van Leer FV", n, ours.l1, ours.cpu_seconds))
    for n in (5, 9, 17):
        cpm = run_scalar_case("step", "cpm", n)
        rows.append(("partflow CPM (initial particles)", n, cpm.l1, cpm.cpu_seconds))
    lines = ["# PyClaw beside partflow: Burgers step", "", (__doc__ or "").split("Usage:")[0].strip(), "",
             "| solver | cells / particles | L1 error | seconds |", "|---|---|---|---|"]
    lines += [f"| {name} | {n} | {l1:.3e} | {s:.3e} |" for name, n, l1, s in rows]
    Path(argv[1]).write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
