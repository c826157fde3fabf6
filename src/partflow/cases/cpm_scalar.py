"""The seed's scalar CPM test cases, each runnable by CPM, UD and Van Leer against its exact solution,
and what all case modules share (:class:`CaseResult`, :func:`sweep`, :func:`shock_position_error`).

The 2x2 cases are in :mod:`partflow.cases.cpm_systems` (shock tubes), :mod:`partflow.cases.cpm_water_hammer`
and :mod:`partflow.cases.cpm_interactions`. Used by the verification studies, the benchmarks and the CLI.
Every runner returns a :class:`CaseResult` with the error in the L1 norm: for CPM the
interpolant integrated piecewise between the break points of both solutions
(:func:`~partflow.cpm.norms.piecewise_l1`; ``samples`` midpoints are kept for the plots), for the finite-volume
schemes ``sum_i |U_i - u(x_i)| dx`` over the cells in the interval (both second-order
consistent on smooth data); for systems the sum of the L1 errors of ``h`` and ``v``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from partflow.cpm.norms import piecewise_l1
from partflow.cpm.scalar import ScalarCPM, Trajectory, sample_particles
from partflow.cpm.system_cpm import SystemTrajectory
from partflow.exact.burgers import (
    burgers_linear_profile,
    burgers_merging_shocks,
    burgers_merging_shocks_positions,
    burgers_riemann,
    burgers_sine,
)
from partflow.fv.hyperbolic1d import ScalarFVLaw, solve_fv
from partflow.systems.scalar import BURGERS, ScalarLaw, linear_advection
from partflow.validation import check_choice, check_integer

METHODS = ("cpm", "upwind", "vanleer")


@dataclass
class CaseResult:
    """One run: method, size (particles incl. shock particles at the end, or cells), error, time."""

    case: str
    method: str
    size: int
    l1: float
    cpu_seconds: float
    x: np.ndarray
    solution: np.ndarray
    exact: np.ndarray
    shock_positions: list[float] = field(default_factory=list)
    exact_shock_positions: list[float] = field(default_factory=list)
    trajectory: Trajectory | SystemTrajectory | None = None
    extra: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ScalarCase:
    """A scalar test: law, domain, initial data and exact solution at ``t_end``."""

    name: str
    law: ScalarLaw
    x_left: float
    x_right: float
    t_end: float
    initial: Callable[[np.ndarray], np.ndarray]
    exact: Callable[[np.ndarray, float], np.ndarray]
    jumps: tuple[float, ...] = ()
    periodic: bool = False
    inflow_left: float | None = None
    evaluation: tuple[float, float] | None = None
    exact_shocks: Callable[[float], list[float]] | None = None
    description: str = ""
    #: where the exact solution at ``t`` is not smooth besides its shocks (jumps carried by pairs)
    exact_kinks: Callable[[float], list[float]] | None = None


def _pulse(x: np.ndarray) -> np.ndarray:
    y = np.mod(x, 1.0)
    return np.where((y > 0.25) & (y < 0.5), 1.0, 0.0) + np.exp(-200.0 * (y - 0.75) ** 2)


#: states and jump positions of the ``merge`` case: two shocks that meet at t = 0.4371
MERGE_STATES = (2.0, 1.6, 0.0)
MERGE_JUMPS = (0.0, 0.4371)

SCALAR_CASES: dict[str, ScalarCase] = {
    "advection": ScalarCase(
        "advection", linear_advection(1.0), 0.0, 1.0, 1.25, _pulse,
        lambda x, t: _pulse(x - t), jumps=(0.25, 0.5), periodic=True,
        exact_kinks=lambda t: [float(np.mod(0.25 + t, 1.0)), float(np.mod(0.5 + t, 1.0))],
        description="u_t + u_x = 0 on the periodic [0, 1), u0 = box 1 on (0.25, 0.5) + exp(-200 (x-0.75)^2), "
                    "t = 1.25."),
    "linear": ScalarCase(
        "linear", BURGERS, -1.0, 1.0, 0.5, lambda x: -x, lambda x, t: burgers_linear_profile(x, t),
        evaluation=(-0.5, 0.5),
        description="Burgers, u0 = -x on [-1, 1], t = 0.5 (focus at t = 1); no inflow particles, error on "
                    "[-0.5, 0.5] (the region fed by the initial particles); FV with exact Dirichlet walls."),
    "step": ScalarCase(
        "step", BURGERS, -1.0, 1.0, 0.5, lambda x: np.where(x < -0.5, 1.0, 0.5),
        lambda x, t: burgers_riemann(x, t, u_left=1.0, u_right=0.5, x0=-0.5), jumps=(-0.5,),
        inflow_left=1.0, exact_shocks=lambda t: [-0.5 + 0.75 * t],
        description="Burgers, u0 = 1 (x < -0.5), 0.5 (x > -0.5) on [-1, 1], t = 0.5, exact shock at "
                    "-0.5 + 0.75 t; inflow u = 1 at x = -1, outflow at x = 1; FV transmissive ghosts."),
    "merge": ScalarCase(
        "merge", BURGERS, -1.0, 2.0, 1.0, lambda x: np.where(x < 0.0, 2.0, np.where(x < MERGE_JUMPS[1], 1.6, 0.0)),
        lambda x, t: burgers_merging_shocks(x, t, states=MERGE_STATES, jumps=MERGE_JUMPS), jumps=MERGE_JUMPS,
        inflow_left=2.0, exact_shocks=lambda t: burgers_merging_shocks_positions(t, states=MERGE_STATES,
                                                                                 jumps=MERGE_JUMPS),
        description="Burgers, u0 = 2 | 1.6 | 0 with jumps at x = 0 and 0.4371 on [-1, 2], t = 1: shocks of "
                    "speeds 1.8 and 0.8 meet at t = 0.4371, x = 0.78678 and go on as one shock of speed 1, at "
                    "x = 1.34968 at t = 1 (exact solution from the Rankine-Hugoniot speeds); inflow u = 2 at "
                    "x = -1, outflow at x = 2; FV transmissive ghosts. The middle state 1.6 makes the mean of "
                    "the two speeds (1.3) differ from the merged speed."),
    "sine": ScalarCase(
        "sine", BURGERS, 0.0, 1.0, 0.3, lambda x: np.sin(2.0 * math.pi * x), burgers_sine, periodic=True,
        exact_shocks=lambda t: [0.5] if t > 1.0 / (2.0 * math.pi) else [],
        description="Burgers, u0 = sin(2 pi x) on the periodic [0, 1), t = 0.3 > t_b = 1/(2 pi); exact "
                    "stationary shock at x = 0.5."),
}


def _fv_ghosts(case: ScalarCase) -> dict[str, object]:
    if case.periodic:
        return {"periodic": True}
    if case.name == "linear":  # exact Dirichlet data
        return {"left": lambda w, t: np.array([case.exact(np.array([case.x_left]), t)[0]]),
                "right": lambda w, t: np.array([case.exact(np.array([case.x_right]), t)[0]])}
    return {}


def fv_shock_positions(x: np.ndarray, u: np.ndarray, guesses: list[float]) -> list[float]:
    """Where the cell values cross the mean of the neighbouring plateaus, nearest each guess."""
    found = []
    for guess in guesses:
        i = int(np.argmin(np.abs(x - guess)))
        lo, hi = max(i - 20, 0), min(i + 20, x.size - 1)
        mid = 0.5 * (u[lo] + u[hi])
        s = np.flatnonzero(np.diff(np.sign(u[lo:hi + 1] - mid)) != 0)
        if s.size == 0:
            found.append(float("nan"))
            continue
        j = lo + s[np.argmin(np.abs(x[lo + s] - guess))]
        found.append(float(x[j] + (mid - u[j]) * (x[j + 1] - x[j]) / (u[j + 1] - u[j])))
    return found


def run_scalar_case(name: str, method: str, size: int, *, samples: int = 20_000,
                    record: int = 0) -> CaseResult:
    """Run scalar case ``name`` with ``size`` initial particles (CPM) or cells (UD, Van Leer).

    CPM set-up: uniform particles, ``add_spacing = 2 L/size``, ``merge_spacing = add_spacing/10``,
    ``merge_jump = 1 %`` of the data range, ``dt_max = add_spacing/(2 max|f'|)`` and steps cut where
    two regular neighbours meet (a shock forms) and where two adjacent shocks meet (they merge);
    a shock meeting a regular particle does not cut the step (it absorbs it). FV: CFL 0.8.
    CPM's ``extra`` carries ``mass_change``, ``int u(t_end) - int u(0)`` over the domain.
    ``record > 0`` keeps that many trajectory frames.
    """
    case = SCALAR_CASES[check_choice("case", name, tuple(SCALAR_CASES))]
    method = check_choice("method", method, METHODS)
    size = check_integer("size", size, minimum=4)
    lo, hi = case.evaluation or (case.x_left, case.x_right)
    xq = lo + (hi - lo) * (np.arange(samples) + 0.5) / samples
    exact_shocks = case.exact_shocks(case.t_end) if case.exact_shocks else []
    start = time.perf_counter()
    if method == "cpm":
        x, u, shocks = sample_particles(case.law, case.initial, case.x_left, case.x_right, size,
                                        periodic=case.periodic, jumps=case.jumps)
        spacing = (case.x_right - case.x_left) / size
        solver = ScalarCPM(case.law, x, u, x_left=case.x_left, x_right=case.x_right,
                           add_spacing=2.0 * spacing, shocks=shocks, inflow_left=case.inflow_left,
                           boundary="periodic" if case.periodic else "open")
        mass_start = solver.integral()
        trajectory = Trajectory() if record else None
        solver.run(np.linspace(0.0, case.t_end, record + 1)[1:] if record else [case.t_end], trajectory)
        cpu = time.perf_counter() - start
        solution = solver.evaluate(xq)
        exact = case.exact(xq, case.t_end)
        breaks = np.concatenate([solver.positions, exact_shocks,
                                 case.exact_kinks(case.t_end) if case.exact_kinks else []])
        l1 = piecewise_l1(lambda q: solver.evaluate(q) - case.exact(q, case.t_end), breaks, lo, hi)
        stats = solver.stats
        shocks = solver.shocks()
        # Lax at every shock particle at the output time, f'(u_L) > sigma > f'(u_R), relative margin
        # (u_L - u_R)/(|u_L| + |u_R|) for Burgers; the kernel moves shocks at sigma = (u_L + u_R)/2
        margins = [(ul - ur) / max(abs(ul) + abs(ur), 1e-300) for _, ul, ur in shocks]
        extra = {"particle_updates": stats.particle_updates, "steps": stats.steps, "additions": stats.additions,
                 "merges": stats.merges, "initial_particles": size,
                 "mass_change": solver.integral() - mass_start}
        if case.law.name == "burgers":
            extra.update(lax_margin=min(margins, default=float("inf")), shock_checks=len(shocks))
        return CaseResult(name, method, solver.n, l1, cpu, xq, solution[None], exact[None],
                          [s[0] for s in shocks], exact_shocks, trajectory, extra)
    result = solve_fv(ScalarFVLaw(case.law), lambda x: case.initial(x)[None], x_left=case.x_left,
                      x_right=case.x_right, cells=size, t_end=case.t_end, scheme=method, **_fv_ghosts(case))
    cpu = time.perf_counter() - start
    inside = (result.centres >= lo) & (result.centres <= hi)
    xc = result.centres[inside]
    exact = case.exact(xc, case.t_end)
    solution = result.primitive[0, inside]
    l1 = float(np.sum(np.abs(solution - exact)) * (case.x_right - case.x_left) / size)
    return CaseResult(name, method, size, l1, cpu, xc, solution[None], exact[None],
                      fv_shock_positions(xc, solution, exact_shocks), exact_shocks, None,
                      {"steps": result.steps})


def sine_mass_drift(count: int, t_end: float = 0.3) -> float:
    """``|int u(t) - int u(0)|`` of CPM for ``u0 = sin(2 pi x)`` (periodic, through the shock)."""
    x, u, _ = sample_particles(BURGERS, lambda x: np.sin(2 * math.pi * x), 0.0, 1.0, count, periodic=True)
    solver = ScalarCPM(BURGERS, x, u, x_left=0.0, x_right=1.0, add_spacing=2.0 / count, boundary="periodic")
    start = solver.integral()
    solver.advance(t_end)
    return abs(solver.integral() - start)


def sweep(runner: Callable[[str, int], CaseResult], sizes: dict[str, list[int]],
          progress: Callable = iter, collect: list[CaseResult] | None = None
          ) -> tuple[pd.DataFrame, dict[str, CaseResult]]:
    """Run ``runner(method, size)`` for every method and size (after one untimed warm-up run per
    method, so that numba compilation is not timed). Returns the table (initial and final size,
    L1, shock-position error, CPU time) and the result of each method's last size; every result
    is appended to ``collect`` if given."""
    for method, ns in sizes.items():
        runner(method, ns[0])
    rows = []
    finest: dict[str, CaseResult] = {}
    for method, n in progress([(m, n) for m, ns in sizes.items() for n in ns]):
        r = runner(method, n)
        rows.append({"method": method, "N (initial)": n, "size (final)": r.size, "L1": r.l1,
                     "shock position error": shock_position_error(r.shock_positions, r.exact_shock_positions),
                     "CPU s": r.cpu_seconds})
        finest[method] = r
        if collect is not None:
            collect.append(r)
    return pd.DataFrame(rows), finest


def shock_position_error(found: list[float], expected: list[float]) -> float:
    """Largest distance from an expected shock to the nearest found one (``nan`` without expected
    shocks, ``inf`` if none was found)."""
    if not expected:
        return float("nan")
    found = [f for f in found if np.isfinite(f)]
    return max(min((abs(f - e) for f in found), default=float("inf")) for e in expected)
