"""The LWR traffic cases (Hwang's slide "Traffic flow (LWR model)"), each runnable by CPM (the Burgers CPM on
``w = f'(rho)``, :mod:`partflow.cpm.traffic`), UD and Van Leer (Godunov's flux, :mod:`partflow.fv.traffic`)
against the exact solutions of :mod:`partflow.exact.traffic`; Greenshields flux with ``u_max = rho_max = 1``.

* ``sine``: ``rho0 = sin(pi x)`` on ``[0, 1]`` (the slide's density in units of ``rho_max``), an empty road
  entering at ``x = 0``, free outflow at ``x = 1``; ``t_b = 1/(2 pi)`` at ``x_b = 1/(2 pi)``; ``t_end = 0.5``
  (after breaking) by default, any ``t_end`` may be asked for.
* ``light``: red to green, a queue ``rho_max`` on ``(-1, 0)`` on ``[-2, 6]``, ``t_end = 5`` (past the clearing
  time 4; the fan's front at 5 stays inside, so no vehicle leaves).
* ``red``: green to red, ``rho_0 = 0.3`` entering at ``x = -2``, the jam ``rho_max`` beyond the light at 0
  (entering at ``x = 1`` with zero flux), ``t_end = 2``: the shock at ``-0.3 t``.

The L1 error is measured as in :mod:`partflow.cases.cpm_scalar` (CPM: the interpolant integrated piecewise between the
break points of both solutions; FV: ``sum_i |rho_i - rho(x_i)| dx``).
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from partflow.cases.cpm_scalar import METHODS, CaseResult, fv_shock_positions
from partflow.cpm.norms import piecewise_l1
from partflow.cpm.scalar import Trajectory
from partflow.cpm.traffic import TrafficCPM
from partflow.exact.traffic import QueueRelease, RedLight, SineTraffic
from partflow.fv.hyperbolic1d import solve_fv
from partflow.fv.traffic import GreenshieldsFVLaw
from partflow.systems.traffic import GreenshieldsLaw
from partflow.validation import check_choice, check_integer, check_real

LAW = GreenshieldsLaw(u_max=1.0, rho_max=1.0)
SINE = SineTraffic(0.0, 1.0, LAW.u_max, LAW.rho_max)
LIGHT = QueueRelease(1.0, LAW.u_max, LAW.rho_max)
RED = RedLight(0.3, LAW.u_max, LAW.rho_max)


@dataclass(frozen=True)
class TrafficCase:
    """One LWR test: domain, default end time, initial density, exact density, jumps, boundary densities."""

    name: str
    x_left: float
    x_right: float
    t_end: float
    initial: Callable[[np.ndarray], np.ndarray]
    exact: Callable[[np.ndarray, float], np.ndarray]
    #: exact shock positions at ``t``, and where the exact density has kinks (fan edges, first characteristic)
    shocks: Callable[[float], list[float]]
    kinks: Callable[[float], list[float]]
    jumps: tuple[float, ...] = ()
    inflow_left: float | None = None
    inflow_right: float | None = None
    description: str = ""


def _sine_shocks(t: float) -> list[float]:
    return [SINE.shock_position(t)] if t > SINE.breaking()[0] else []


TRAFFIC_CASES: dict[str, TrafficCase] = {
    "sine": TrafficCase(
        "sine", SINE.x_left, SINE.x_right, 0.5, SINE.initial, SINE.density, _sine_shocks,
        lambda t: [] if t > SINE.breaking()[0] else [SINE.x_left + LAW.u_max * t], inflow_left=0.0,
        description="rho0 = sin(pi x) on [0, 1] (rho_max = u_max = 1), inflow rho = 0 at x = 0, free outflow at "
                    "x = 1; t_b = 1/(2 pi) at x_b = 1/(2 pi); exact by characteristics (Brent per point) and, after "
                    "t_b, the shock from the Lax-Oleinik vehicle count."),
    "light": TrafficCase(
        "light", -2.0, 6.0, 5.0, lambda x: np.where((x > -LIGHT.queue_length) & (x < 0.0), LAW.rho_max, 0.0),
        LIGHT.density, lambda t: [LIGHT.tail(t)], lambda t: [-LAW.u_max * t, 0.0, LAW.u_max * t],
        jumps=(-LIGHT.queue_length, 0.0), inflow_left=0.0,
        description="red to green: queue rho_max on (-1, 0), empty road elsewhere on [-2, 6], light at 0 green "
                    "from t = 0; tail x_s = -1 until t = 1, then t - 2 sqrt(t); clearing time 4; t = 5."),
    "red": TrafficCase(
        "red", -2.0, 1.0, 2.0, lambda x: np.where(x < 0.0, RED.rho_0, LAW.rho_max), RED.density,
        lambda t: [RED.shock_speed * t], lambda t: [], jumps=(0.0,), inflow_left=RED.rho_0,
        inflow_right=LAW.rho_max,
        description="green to red: rho_0 = 0.3 entering at x = -2, jam rho_max beyond the light at 0 (zero flux "
                    "in at x = 1); shock rho_0 | rho_max at s t, s = -f(rho_0)/(rho_max - rho_0) = -0.3; t = 2."),
}


def traffic_cpm(case: TrafficCase, size: int, **options: object) -> TrafficCPM:
    """CPM of ``case`` with ``size`` uniform initial particles, spacing ``h = L/(size - 1)``.

    Set-up (``options`` override it): ``add_spacing = 2 h``, twice the initial spacing, so that before the sine
    breaks no gap of the smooth part opens that far (the characteristic map stretches gaps by
    ``1 + 2 pi t < 2`` for ``t < t_b``) and every particle keeps the value it started with; ``merge_jump = 0``:
    only neighbours of equal value merge. A merge of the default 1 % of the data range would, in the sine's
    steepening front, replace two exact values by their mean before ``t_b`` (a compression ends in the shock,
    which absorbs those particles anyway); ``merge_spacing = add_spacing/10``, ``dt_max = h/u_max``.
    """
    settings: dict[str, object] = {"merge_jump": 0.0}
    settings.update(options)
    return TrafficCPM(LAW, case.initial, x_left=case.x_left, x_right=case.x_right, count=size, jumps=case.jumps,
                      inflow_left=case.inflow_left, inflow_right=case.inflow_right, **settings)


def _ghost(rho: float | None):
    return None if rho is None else (lambda w, t: np.array([rho]))


def run_traffic_case(name: str, method: str, size: int, *, t_end: float | None = None, samples: int = 4000,
                     record: int = 0) -> CaseResult:
    """Run traffic case ``name`` to ``t_end`` (the case's default if ``None``) with ``size`` initial particles
    (CPM) or cells (UD, Van Leer; CFL 0.8, the boundary densities as Dirichlet ghosts, otherwise transmissive).
    CPM's ``extra`` holds the vehicle count at the start and the end and the step and event counts;
    ``record > 0`` keeps that many trajectory frames. The solution and exact arrays are densities."""
    case = TRAFFIC_CASES[check_choice("case", name, tuple(TRAFFIC_CASES))]
    method = check_choice("method", method, METHODS)
    size = check_integer("size", size, minimum=4)
    t_end = case.t_end if t_end is None else check_real("t_end", t_end, low=0.0, low_open=True)
    lo, hi = case.x_left, case.x_right
    xq = lo + (hi - lo) * (np.arange(samples) + 0.5) / samples
    exact_shocks = case.shocks(t_end)
    start = time.perf_counter()
    if method == "cpm":
        solver = traffic_cpm(case, size)
        vehicles_start = solver.vehicles()
        trajectory = Trajectory() if record else None
        solver.run(np.linspace(0.0, t_end, record + 1)[1:] if record else [t_end], trajectory)
        cpu = time.perf_counter() - start
        breaks = np.concatenate([solver.positions, exact_shocks, case.kinks(t_end)])
        l1 = piecewise_l1(lambda q: solver.evaluate(q) - case.exact(q, t_end), breaks, lo, hi, points=4, pieces=2)
        stats = solver.stats
        extra = {"steps": stats.steps, "additions": stats.additions, "merges": stats.merges,
                 "shocks_created": stats.shocks_created, "initial_particles": size, "dt_max": solver.dt_max,
                 "vehicles_start": vehicles_start, "vehicles_end": solver.vehicles()}
        return CaseResult(name, method, solver.n, l1, cpu, xq, solver.evaluate(xq)[None], case.exact(xq, t_end)[None],
                          [s[0] for s in solver.shocks()], exact_shocks, trajectory, extra)
    result = solve_fv(GreenshieldsFVLaw(LAW), lambda x: case.initial(x)[None], x_left=lo, x_right=hi, cells=size,
                      t_end=t_end, scheme=method, left=_ghost(case.inflow_left), right=_ghost(case.inflow_right))
    cpu = time.perf_counter() - start
    exact = case.exact(result.centres, t_end)
    solution = result.primitive[0]
    l1 = float(np.sum(np.abs(solution - exact)) * (hi - lo) / size)
    return CaseResult(name, method, size, l1, cpu, result.centres, solution[None], exact[None],
                      fv_shock_positions(result.centres, solution, exact_shocks), exact_shocks, None,
                      {"steps": result.steps, "vehicles_end": float(np.sum(solution) * (hi - lo) / size)})


def sine_breaking(size: int, *, iterations: int = 40) -> dict[str, float]:
    """When and where CPM's sine breaks: the run advances one ``dt_max`` at a time until a shock particle exists,
    then bisects that step (on copies of the state before it) to the creation time. Returns ``t_b``, ``x_b``
    (the new shock particle's place), ``dt_max`` and the initial spacing ``h``."""
    case = TRAFFIC_CASES["sine"]
    size = check_integer("size", size, minimum=4)
    solver = traffic_cpm(case, size)
    step = solver.dt_max
    while solver.stats.shocks_created == 0:
        before = copy.deepcopy(solver)
        solver.advance(solver.time + step)
    low, high = before.time, solver.time
    for _ in range(iterations):
        trial = copy.deepcopy(before)
        middle = 0.5 * (low + high)
        trial.advance(middle)
        low, high = (low, middle) if trial.stats.shocks_created else (middle, high)
    trial = copy.deepcopy(before)
    trial.advance(high)
    return {"t_b": high, "x_b": trial.shocks()[0][0], "dt_max": step,
            "h": (case.x_right - case.x_left) / (size - 1)}


def sine_particle_error(size: int, times: list[float], **options: object) -> float:
    """``max |rho_p - rho(x_p, t)|`` over the regular particles inside ``[x_L, x_R]`` at each of ``times`` (CPM
    values at the particles: exact up to the round-off of the paths while no particle is added or merged)."""
    case = TRAFFIC_CASES["sine"]
    solver = traffic_cpm(case, check_integer("size", size, minimum=4), **options)
    worst = 0.0
    for t in times:
        solver.advance(t)
        x = solver.positions
        keep = ~solver.is_shock & (x >= case.x_left) & (x <= case.x_right)
        worst = max(worst, float(np.max(np.abs(solver.densities[keep] - SINE.density(x[keep], t)))))
    return worst


def light_clearing(size: int) -> dict[str, float]:
    """The light's clearing time by CPM, two ways, sampling every ``dt_max`` from ``t = 0``: (a) the queue's tail
    (the shock particle, the last car) crossing ``x = 0``, interpolated linearly between the samples either side;
    (b) from vehicle counts: at the last sample with vehicles left behind the light, ``Q = int_{x_L}^0 rho``
    divided by the flux ``f(rho(0))`` through the light (the time the remaining queue needs to pass).
    Also the vehicles at ``t = 0`` and at the end, and the tail's place at the end against the exact one."""
    case = TRAFFIC_CASES["light"]
    solver = traffic_cpm(case, check_integer("size", size, minimum=4))
    vehicles_start = solver.vehicles()
    step = solver.dt_max
    previous: tuple[float, float] | None = None
    by_tail = by_count = float("nan")
    while solver.time < case.t_end and (np.isnan(by_tail) or np.isnan(by_count)):
        tail = max(x for x, _, _ in solver.shocks())
        queue = solver.vehicles(case.x_left, 0.0)
        if np.isnan(by_tail) and tail >= 0.0 and previous is not None:
            t0, x0 = previous
            by_tail = t0 + (0.0 - x0) * (solver.time - t0) / (tail - x0)
        flux = float(LAW.flux(solver.evaluate(np.array([0.0])))[0])
        if np.isnan(by_count) and 0.0 < queue <= flux * step:
            by_count = solver.time + queue / flux
        previous = (solver.time, tail)
        solver.advance(min(solver.time + step, case.t_end))
    solver.advance(case.t_end)
    return {"by_tail": by_tail, "by_count": by_count, "dt_max": step, "vehicles_start": vehicles_start,
            "vehicles_end": solver.vehicles(), "tail_end": max(x for x, _, _ in solver.shocks()),
            "particles": solver.n}
