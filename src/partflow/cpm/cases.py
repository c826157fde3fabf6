"""The seed's CPM test cases, each runnable by CPM, UD and Van Leer against its exact solution.

Used by the verification studies (``verification/studies/cpm.py``), the benchmarks and the CLI.
Every runner returns a :class:`CaseResult` with the error in the L1 norm: for CPM the
interpolant sampled at ``samples`` midpoints of the evaluation interval, for the finite-volume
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

from partflow.cpm.scalar import BURGERS, ScalarCPM, ScalarLaw, Trajectory, linear_advection, sample_particles
from partflow.cpm.system_cpm import SystemCPM, SystemTrajectory
from partflow.cpm.systems import IsothermalSystem
from partflow.exact.burgers import burgers_linear_profile, burgers_riemann, burgers_sine
from partflow.exact.isothermal import isothermal_riemann
from partflow.fv.hyperbolic1d import ScalarFVLaw, SystemFVLaw, solve_fv
from partflow.validation import check_choice, check_integer, check_real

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


def _pulse(x: np.ndarray) -> np.ndarray:
    y = np.mod(x, 1.0)
    return np.where((y > 0.25) & (y < 0.5), 1.0, 0.0) + np.exp(-200.0 * (y - 0.75) ** 2)


SCALAR_CASES: dict[str, ScalarCase] = {
    "advection": ScalarCase(
        "advection", linear_advection(1.0), 0.0, 1.0, 1.25, _pulse,
        lambda x, t: _pulse(x - t), jumps=(0.25, 0.5), periodic=True,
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


def _fv_shock_positions(x: np.ndarray, u: np.ndarray, guesses: list[float]) -> list[float]:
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
    ``merge_jump = 1 %`` of the data range, ``dt_max = add_spacing/(2 max|f'|)`` and steps cut at
    every collision of neighbours. FV: CFL 0.8. ``record > 0`` keeps that many trajectory frames.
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
        trajectory = Trajectory() if record else None
        solver.run(np.linspace(0.0, case.t_end, record + 1)[1:] if record else [case.t_end], trajectory)
        cpu = time.perf_counter() - start
        solution = solver.evaluate(xq)
        exact = case.exact(xq, case.t_end)
        l1 = float(np.mean(np.abs(solution - exact)) * (hi - lo))
        stats = solver.stats
        return CaseResult(name, method, solver.n, l1, cpu, xq, solution[None], exact[None],
                          [s[0] for s in solver.shocks()], exact_shocks, trajectory,
                          {"particle_updates": stats.particle_updates, "steps": stats.steps,
                           "additions": stats.additions, "merges": stats.merges,
                           "initial_particles": size})
    result = solve_fv(ScalarFVLaw(case.law), lambda x: case.initial(x)[None], x_left=case.x_left,
                      x_right=case.x_right, cells=size, t_end=case.t_end, scheme=method, **_fv_ghosts(case))
    cpu = time.perf_counter() - start
    inside = (result.centres >= lo) & (result.centres <= hi)
    xc = result.centres[inside]
    exact = case.exact(xc, case.t_end)
    solution = result.primitive[0, inside]
    l1 = float(np.sum(np.abs(solution - exact)) * (case.x_right - case.x_left) / size)
    return CaseResult(name, method, size, l1, cpu, xc, solution[None], exact[None],
                      _fv_shock_positions(xc, solution, exact_shocks), exact_shocks, None,
                      {"steps": result.steps})


SHOCK_TUBES = {"tube1": (2.0, 0.0, 1.0, 0.0), "tube2": (1.0, 0.0, 1.0, -1.0), "tube3": (1.0, -1.0, 1.0, 0.0)}


def run_shock_tube(name: str, method: str, size: int, *, t_end: float = 0.25, samples: int = 20_000,
                   record: int = 0, states: tuple[float, float, float, float] | None = None,
                   ramp: bool = False) -> CaseResult:
    """Seed "Shock Tube Problem (1)-(3)": ``(h_L, v_L | h_R, v_R)`` at ``x = 0.5`` on ``[0, 1]``,
    free (transmissive) ends, isothermal system without friction, compared at ``t_end`` (before
    any wave reaches an end). CPM: ``size`` uniform particles per family, ``add_spacing = 1/(size-1)``,
    Heun steps at CFL 0.5 on ``add_spacing``; the initial jump is split with the Riemann middle state,
    or, with ``ramp=True``, replaced by a linear ramp over ``x = 0.5 +- 1/(size-1)`` so that CPM has to
    form the shocks itself where particles cross (the ramp data are O(h) from the Riemann data).
    ``states = (h_L, v_L, h_R, v_R)`` replaces the named tube's states."""
    if states is None:
        hl, vl, hr, vr = SHOCK_TUBES[check_choice("tube", name, tuple(SHOCK_TUBES))]
    else:
        hl, vl, hr, vr = (check_real(f"states[{i}]", v) for i, v in enumerate(states))
    method = check_choice("method", method, METHODS)
    size = check_integer("size", size, minimum=4)
    t_end = check_real("t_end", t_end, low=0.0, low_open=True)
    system = IsothermalSystem()
    exact = isothermal_riemann(hl, vl, hr, vr, 0.5)
    exact_shocks = [0.5 + s * t_end for s in exact.shock_speeds if s is not None]
    width = 1.0 / (size - 1) if ramp and method == "cpm" else 0.0

    def profile(left: float, right: float) -> Callable[[np.ndarray], np.ndarray]:
        if width == 0.0:
            return lambda x: np.where(x < 0.5, left, right)
        return lambda x: left + (right - left) * np.clip((x - 0.5 + width) / (2.0 * width), 0.0, 1.0)

    h0, v0 = profile(hl, hr), profile(vl, vr)
    start = time.perf_counter()
    if method == "cpm":
        solver = SystemCPM.from_profile(system, h0, v0, x_left=0.0, x_right=1.0, count=size,
                                        jumps=() if ramp else (0.5,), add_spacing=1.0 / (size - 1))
        mass0, momentum0 = solver.integrals()
        trajectory = SystemTrajectory() if record else None
        solver.run(np.linspace(0.0, t_end, record + 1)[1:] if record else [t_end], trajectory)
        cpu = time.perf_counter() - start
        xq = (np.arange(samples) + 0.5) / samples
        h, v = solver.evaluate(xq)
        he, ve = exact.sample(xq, t_end)
        l1 = float(np.mean(np.abs(h - he) + np.abs(v - ve)))
        mass, momentum = solver.integrals()
        # flux balance through the ends (constant end states): d/dt int U = F(U_L) - F(U_R)
        fl = system.flux(system.conservative(np.array([hl]), np.array([vl])))[:, 0]
        fr = system.flux(system.conservative(np.array([hr]), np.array([vr])))[:, 0]
        return CaseResult(name, method, solver.particle_count(), l1, cpu, xq, np.array([h, v]),
                          np.array([he, ve]), [s.x for s in solver.shocks], exact_shocks, trajectory,
                          {"mass_balance": mass - mass0 - t_end * (fl[0] - fr[0]),
                           "momentum_balance": momentum - momentum0 - t_end * (fl[1] - fr[1]),
                           "initial_particles": 2 * size, "steps": solver.stats.steps})
    result = solve_fv(SystemFVLaw(system), lambda x: np.array([h0(x), v0(x)]), x_left=0.0, x_right=1.0,
                      cells=size, t_end=t_end, scheme=method)
    cpu = time.perf_counter() - start
    he, ve = exact.sample(result.centres, t_end)
    l1 = float(np.sum(np.abs(result.primitive[0] - he) + np.abs(result.primitive[1] - ve)) / size)
    return CaseResult(name, method, size, l1, cpu, result.centres, result.primitive, np.array([he, ve]),
                      _fv_shock_positions(result.centres, result.primitive[0], exact_shocks), exact_shocks,
                      None, {"steps": result.steps})


def sine_mass_drift(count: int, t_end: float = 0.3) -> float:
    """``|int u(t) - int u(0)|`` of CPM for ``u0 = sin(2 pi x)`` (periodic, through the shock)."""
    x, u, _ = sample_particles(BURGERS, lambda x: np.sin(2 * math.pi * x), 0.0, 1.0, count, periodic=True)
    solver = ScalarCPM(BURGERS, x, u, x_left=0.0, x_right=1.0, add_spacing=2.0 / count, boundary="periodic")
    start = solver.integral()
    solver.advance(t_end)
    return abs(solver.integral() - start)


def sweep(runner: Callable[[str, int], CaseResult], sizes: dict[str, list[int]],
          progress: Callable = iter) -> tuple[pd.DataFrame, dict[str, CaseResult]]:
    """Run ``runner(method, size)`` for every method and size (after one untimed warm-up run per
    method, so that numba compilation is not timed). Returns the table (initial and final size,
    L1, shock-position error, CPU time) and the result of each method's last size."""
    for method, ns in sizes.items():
        runner(method, ns[0])
    rows = []
    finest: dict[str, CaseResult] = {}
    for method, n in progress([(m, n) for m, ns in sizes.items() for n in ns]):
        r = runner(method, n)
        shock_error = max((abs(a - b) for a, b in zip(r.shock_positions, r.exact_shock_positions, strict=False)),
                          default=float("nan"))
        rows.append({"method": method, "N (initial)": n, "size (final)": r.size, "L1": r.l1,
                     "shock position error": shock_error, "CPU s": r.cpu_seconds})
        finest[method] = r
    return pd.DataFrame(rows), finest


def ramp_table(tube: str, sizes) -> pd.DataFrame:
    """CPM on shock tube ``tube`` started from the ramp data (``ramp=True``) for each size: L1,
    shock-position error, shocks formed, mass balance and CPU time."""
    rows = []
    for n in sizes:
        r = run_shock_tube(tube, "cpm", n, ramp=True)
        errors = [abs(a - b) for a, b in zip(sorted(r.shock_positions), sorted(r.exact_shock_positions),
                                             strict=False)]
        rows.append({"N (initial)": n, "size (final)": r.size, "L1": r.l1,
                     "shock position error": max(errors, default=float("nan")),
                     "shocks": len(r.shock_positions), "mass balance": r.extra["mass_balance"],
                     "CPU s": r.cpu_seconds})
    return pd.DataFrame(rows)
