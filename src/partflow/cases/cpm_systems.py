"""2x2 cases on ``[0, 1]`` for CPM, UD and Van Leer: the common runner and the seed's shock tubes.

:func:`run_system_case` runs any :class:`SystemSetup` (initial data, exact solution, boundary
conditions); the shock tubes of Hwang's slide "Shock Tube Problem (1)-(3)" and their ramp-started variants
are built on it here, the shock interactions in :mod:`partflow.cases.cpm_interactions`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from partflow.cases.cpm_scalar import METHODS, CaseResult, fv_shock_positions, shock_position_error
from partflow.cpm.boundaries import Boundary
from partflow.cpm.norms import piecewise_l1
from partflow.cpm.system_cpm import SystemCPM, SystemTrajectory
from partflow.errors import PartflowError, SimulationBlowUpError
from partflow.exact.isothermal import isothermal_riemann
from partflow.fv.hyperbolic1d import SystemFVLaw, solve_fv
from partflow.systems.characteristic import CharacteristicSystem, IsothermalSystem
from partflow.validation import check_choice, check_integer, check_real


@dataclass(frozen=True)
class SystemSetup:
    """A 2x2 case on ``[0, 1]``: initial ``h0, v0``, the jumps CPM splits exactly, the exact solution
    ``exact(x, t) -> (h, v)`` and shock positions ``exact_shocks(t)``, boundary conditions for CPM
    (``left``/``right``) and ghost rules for FV (``fv_left``/``fv_right``), and the interval where
    the exact solution holds (``evaluation``)."""

    system: CharacteristicSystem
    h0: Callable[[np.ndarray], np.ndarray]
    v0: Callable[[np.ndarray], np.ndarray]
    exact: Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray]]
    exact_shocks: Callable[[float], list[float]]
    jumps: tuple[float, ...] = ()
    left: Boundary | None = None
    right: Boundary | None = None
    fv_left: Callable | None = None
    fv_right: Callable | None = None
    evaluation: tuple[float, float] = (0.0, 1.0)
    exact_breaks: Callable[[float], np.ndarray] | None = None


def shock_diagnostics(solver: SystemCPM) -> dict[str, float]:
    """The Rankine-Hugoniot and Lax record of a CPM run (every shock particle after every step):
    ``rh_residual`` (largest relative residual), ``lax_margin`` (smallest relative margin, ``inf``
    without shocks), ``shock_state`` (largest ``|h|, |v|`` beside a shock), ``shock_checks`` (shock
    states checked) and ``max_sweeps`` (of the shock-state fixed point)."""
    stats = solver.stats
    return {"rh_residual": stats.max_rh_residual, "lax_margin": stats.min_lax_margin,
            "shock_state": stats.max_shock_state, "shock_checks": stats.shock_checks,
            "max_sweeps": stats.max_sweeps}


def run_system_case(name: str, method: str, size: int, setup: SystemSetup, *, t_end: float, samples: int = 20_000,
                    record: int = 0, balances: bool = False) -> tuple[CaseResult, SystemCPM | None]:
    """Run a 2x2 case with CPM (``size`` particles per family on a uniform grid, ``add_spacing =
    1/(size-1)``, Heun steps at CFL 0.5) or a FV scheme (``size`` cells, CFL 0.8) to ``t_end``. The
    error is ``int |h - h_e| + |v - v_e| dx`` over ``setup.evaluation`` (CPM: the interpolant on
    ``samples`` midpoints; FV: the cell averages). With ``balances`` (free ends whose states stay
    those of the initial data) ``extra`` holds the CPM mass and momentum balances
    ``int U(t) - int U(0) - t (F(U(0)) - F(U(1)))`` (:meth:`SystemCPM.integrals`). Returns the result
    and the CPM solver (``None`` for FV)."""
    method = check_choice("method", method, METHODS)
    size = check_integer("size", size, minimum=4)
    t_end = check_real("t_end", t_end, low=0.0, low_open=True)
    lo, hi = setup.evaluation
    exact_shocks = [x for x in setup.exact_shocks(t_end) if lo <= x <= hi]
    start = time.perf_counter()
    if method == "cpm":
        solver = SystemCPM.from_profile(setup.system, setup.h0, setup.v0, x_left=0.0, x_right=1.0, count=size,
                                        jumps=setup.jumps, add_spacing=1.0 / (size - 1), left=setup.left,
                                        right=setup.right)
        initial = solver.integrals() if balances else (0.0, 0.0)
        trajectory = SystemTrajectory() if record else None
        solver.run(np.linspace(0.0, t_end, record + 1)[1:] if record else [t_end], trajectory)
        cpu = time.perf_counter() - start
        xq = lo + (hi - lo) * (np.arange(samples) + 0.5) / samples
        h, v = solver.evaluate(xq)
        he, ve = setup.exact(xq, t_end)
        breaks = solver.breakpoints()
        if setup.exact_breaks is not None:
            breaks = np.concatenate([breaks, setup.exact_breaks(t_end)])
        l1 = piecewise_l1(lambda x: np.array(solver.evaluate(x)) - np.array(setup.exact(x, t_end)), breaks, lo, hi)
        extra = {"initial_particles": 2 * size, "steps": solver.stats.steps, **shock_diagnostics(solver),
                 "system": setup.system.name,
                 "final_shocks": [(s.sigma, *map(float, s.w_left), *map(float, s.w_right)) for s in solver.shocks]}
        if balances:  # constant end states: d/dt int U = F(U(0)) - F(U(1))
            ends = np.array([0.0, 1.0])
            fl, fr = setup.system.flux(setup.system.conservative(setup.h0(ends), setup.v0(ends))).T
            final = solver.integrals()
            extra.update(mass_balance=final[0] - initial[0] - t_end * (fl[0] - fr[0]),
                         momentum_balance=final[1] - initial[1] - t_end * (fl[1] - fr[1]))
        return CaseResult(name, method, solver.particle_count(), l1, cpu, xq, np.array([h, v]), np.array([he, ve]),
                          [s.x for s in solver.shocks], exact_shocks, trajectory, extra), solver
    result = solve_fv(SystemFVLaw(setup.system), lambda x: np.array([setup.h0(x), setup.v0(x)]), x_left=0.0,
                      x_right=1.0, cells=size, t_end=t_end, scheme=method, left=setup.fv_left, right=setup.fv_right)
    cpu = time.perf_counter() - start
    inside = (result.centres >= lo) & (result.centres <= hi)
    xc = result.centres[inside]
    he, ve = setup.exact(xc, t_end)
    h, v = result.primitive[:, inside]
    l1 = float(np.sum(np.abs(h - he) + np.abs(v - ve)) / size)
    return CaseResult(name, method, size, l1, cpu, xc, np.array([h, v]), np.array([he, ve]),
                      fv_shock_positions(xc, h, exact_shocks), exact_shocks, None, {"steps": result.steps}), None


SHOCK_TUBES = {"tube1": (2.0, 0.0, 1.0, 0.0), "tube2": (1.0, 0.0, 1.0, -1.0), "tube3": (1.0, -1.0, 1.0, 0.0)}


def run_shock_tube(name: str, method: str, size: int, *, t_end: float = 0.25, samples: int = 20_000,
                   record: int = 0, states: tuple[float, float, float, float] | None = None,
                   ramp: bool = False, ramp_width: float | None = None) -> CaseResult:
    """Hwang's slide "Shock Tube Problem (1)-(3)": ``(h_L, v_L | h_R, v_R)`` at ``x = 0.5`` on ``[0, 1]``,
    free (transmissive) ends, isothermal system without friction, compared at ``t_end`` (before
    any wave reaches an end) with the exact Riemann solution. CPM: ``size`` uniform particles per
    family (:func:`run_system_case`); the initial jump is split with the Riemann middle state, or,
    with ``ramp=True``, replaced by a linear ramp over ``x = 0.5 +- ramp_width`` (default ``1/(size-1)``
    for CPM, a jump for FV) so that CPM has to form the shocks itself where particles cross; the ramp
    data are ``O(ramp_width)`` from the Riemann data, and so is their exact solution.
    ``states = (h_L, v_L, h_R, v_R)`` replaces the named tube's states. ``extra`` holds the CPM mass
    and momentum balances (:func:`run_system_case`)."""
    if states is None:
        hl, vl, hr, vr = SHOCK_TUBES[check_choice("tube", name, tuple(SHOCK_TUBES))]
    else:
        hl, vl, hr, vr = (check_real(f"states[{i}]", v) for i, v in enumerate(states))
    size = check_integer("size", size, minimum=4)
    if ramp_width is not None:
        width = check_real("ramp_width", ramp_width, low=0.0, high=0.5)
    else:
        width = 1.0 / (size - 1) if ramp and method == "cpm" else 0.0
    system = IsothermalSystem()
    exact = isothermal_riemann(hl, vl, hr, vr, 0.5)

    def profile(left: float, right: float) -> Callable[[np.ndarray], np.ndarray]:
        if width == 0.0:
            return lambda x: np.where(x < 0.5, left, right)
        return lambda x: left + (right - left) * np.clip((x - 0.5 + width) / (2.0 * width), 0.0, 1.0)

    setup = SystemSetup(system, profile(hl, hr), profile(vl, vr), exact.sample,
                        lambda t: [0.5 + s * t for s in exact.shock_speeds if s is not None],
                        jumps=() if ramp or width > 0.0 else (0.5,), exact_breaks=exact.breakpoints)
    t_end = check_real("t_end", t_end, low=0.0, low_open=True)
    label = f"shock tube ({hl:.17g}, {vl:.17g} | {hr:.17g}, {vr:.17g}) to t_end = {t_end:.17g}"
    try:
        return run_system_case(name, method, size, setup, t_end=t_end, samples=samples, record=record,
                               balances=True)[0]
    except SimulationBlowUpError as error:  # name the case in the one-line message
        raise SimulationBlowUpError(f"{label}: {error}", step=error.step, time=error.time) from None
    except PartflowError as error:
        raise type(error)(f"{label}: {error}") from None


def ramp_table(tube: str, sizes, *, reference_cells: int, fixed_width: float | None = None,
               collect: list[CaseResult] | None = None) -> pd.DataFrame:
    """CPM on shock tube ``tube`` started from ramp data, for each size ``N``: the ramp half-width is
    ``1/(N-1)`` (or ``fixed_width``). Besides the errors against the Riemann solution (L1, shock
    position) the table compares with a *reference* of the same ramp data, Van Leer on
    ``reference_cells`` cells: its own L1 and shock offset from the Riemann solution (what the data
    differ by, independent of CPM), and CPM's L1 (of its cell averages) and shock position against
    it; then the number of shocks, the mass and momentum balances and the CPU time. Each CPM result
    is appended to ``collect`` if given."""
    cells = check_integer("reference_cells", reference_cells, minimum=4)
    per_cell = -(-20_000 // cells)  # CPM samples per reference cell: cell averages against the FV averages
    rows = []
    references: dict[float, CaseResult] = {}
    for n in sizes:
        width = 1.0 / (n - 1) if fixed_width is None else check_real("fixed_width", fixed_width, low=0.0, high=0.5)
        r = run_shock_tube(tube, "cpm", n, ramp=True, ramp_width=width, samples=cells * per_cell)
        if collect is not None:
            collect.append(r)
        if width not in references:
            references[width] = run_shock_tube(tube, "vanleer", cells, ramp_width=width)
        ref = references[width]
        ref_shocks = fv_shock_positions(ref.x, ref.solution[0], r.shock_positions) if r.shock_positions else []
        rows.append({"N (initial)": n, "size (final)": r.size, "L1": r.l1,
                     "shock position error": shock_position_error(r.shock_positions, r.exact_shock_positions),
                     "reference L1": ref.l1,
                     "reference shock offset": shock_position_error(ref_shocks, r.exact_shock_positions),
                     "L1 vs reference": float(np.mean(np.abs(r.solution.reshape(2, cells, per_cell).mean(axis=2)
                                                             - ref.solution).sum(axis=0))),
                     "shock error vs reference": shock_position_error(r.shock_positions, ref_shocks),
                     "shocks": len(r.shock_positions), "mass balance": r.extra["mass_balance"],
                     "momentum balance": r.extra["momentum_balance"], "CPU s": r.cpu_seconds})
    return pd.DataFrame(rows)
