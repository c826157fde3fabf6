"""The seed's water-hammer cases (valve closure, start-up, periodic forcing) for CPM, UD and Van Leer.

Used by the verification studies, the tests and the CLI; see :mod:`partflow.cases.cpm_scalar` for the
common :class:`~partflow.cases.cpm_scalar.CaseResult`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np
import pandas as pd

from partflow.cases.cpm_scalar import METHODS, CaseResult
from partflow.cases.cpm_systems import shock_diagnostics
from partflow.cpm.boundaries import HeadBoundary, constant_head, periodic_head, valve_closure
from partflow.cpm.system_cpm import SystemCPM, SystemTrajectory
from partflow.errors import InvalidArgumentError
from partflow.exact.water_hammer import forced_response, linear_water_hammer
from partflow.fv.hyperbolic1d import SystemFVLaw, solve_fv
from partflow.systems.characteristic import IsothermalSystem, LinearAcousticSystem
from partflow.validation import check_choice, check_integer, check_real


def reservoir_ghost(head: float, *, at_left: bool = True) -> Callable[[np.ndarray, float], np.ndarray]:
    """FV wall state at a reservoir ``h = h_B``: the leaving invariant from the interior, ``w-`` at the
    left end (``v = h_B - 2 w-``) or ``w+`` at the right end (``v = 2 w+ - h_B``)."""
    def ghost(w: np.ndarray, t: float) -> np.ndarray:
        if at_left:
            return np.array([head, head - (w[0] - w[1])])
        return np.array([head, w[0] + w[1] - head])
    return ghost


def valve_ghost(velocity: Callable[[float], float]) -> Callable[[np.ndarray, float], np.ndarray]:
    """FV wall state at a valve: ``w+`` from the interior, ``v = v_B(t)``, ``h = 2 w+ - v_B``."""
    def ghost(w: np.ndarray, t: float) -> np.ndarray:
        vb = float(velocity(t))
        return np.array([w[0] + w[1] - vb, vb])
    return ghost


def run_valve(method: str, size: int, *, v0: float = 1e-3, closure_time: float = 0.0, t0: float = 0.1,
              system: str = "linear", t_end: float = 12.0, sample_interval: float = 2e-3,
              record: int = 0) -> CaseResult:
    """Hwang's slide "Sudden Valve Closure" / "Valve Closure Over Finite Time" on ``[0, 1]`` without friction:
    ``h(x, 0) = 0``, ``v(x, 0) = v0``; reservoir ``h(0, t) = 0``; valve ``v(1, t)`` from
    :func:`valve_closure` (sudden at ``t0`` if ``closure_time = 0``, else the cosine law).
    ``system``: ``"linear"`` (linear water hammer) or ``"isothermal"`` (the seed's system).
    Returns the head history at the valve, sampled every ``sample_interval`` at
    ``t = (k + 1/2) sample_interval``, against the exact linear solution; ``l1`` is
    ``mean |h - h_exact| / v0`` over the samples. CPM: ``size`` particles per family,
    ``add_spacing = 1/(size - 1)``, CFL 0.5; FV: characteristic ghost cells, CFL 0.8."""
    method = check_choice("method", method, METHODS)
    size = check_integer("size", size, minimum=4)
    v0 = check_real("v0", v0, low=0.0, low_open=True)
    model = {"linear": LinearAcousticSystem, "isothermal": IsothermalSystem}[
        check_choice("system", system, ("linear", "isothermal"))]()
    sample_interval = check_real("sample_interval", sample_interval, low=0.0, low_open=True)
    t_end = check_real("t_end", t_end, low=sample_interval)
    valve = valve_closure(v0, t0, closure_time)
    times = (np.arange(int(t_end / sample_interval)) + 0.5) * sample_interval
    start = time.perf_counter()
    trajectory = None
    if method == "cpm":
        solver = SystemCPM.from_profile(model, lambda x: 0.0 * x, lambda x: v0 + 0.0 * x, x_left=0.0,
                                        x_right=1.0, count=size, add_spacing=1.0 / (size - 1),
                                        left=constant_head(0.0), right=valve, merge_jump=1e-6 * v0)
        head = np.array([hv[0] for hv in solver.run(times, probe=1.0)])
        if record:
            trajectory = SystemTrajectory()
            replay = SystemCPM.from_profile(model, lambda x: 0.0 * x, lambda x: v0 + 0.0 * x, x_left=0.0,
                                            x_right=1.0, count=size, add_spacing=1.0 / (size - 1),
                                            left=constant_head(0.0), right=valve, merge_jump=1e-6 * v0)
            replay.run(np.linspace(0.0, t_end, record + 1)[1:], trajectory)
        count = solver.particle_count()
        diagnostics = shock_diagnostics(solver)
    else:
        diagnostics = {}
        result = solve_fv(SystemFVLaw(model), lambda x: np.array([0.0 * x, v0 + 0.0 * x]), x_left=0.0,
                          x_right=1.0, cells=size, t_end=t_end, scheme=method, left=reservoir_ghost(0.0),
                          right=valve_ghost(valve.velocity), probe_cell=size - 1)
        t_hist = np.array([0.0] + [t for t, _ in result.history])
        last = np.array([[0.0, v0]] + [w for _, w in result.history])
        wall = last[:, 0] + last[:, 1] - np.array([valve.velocity(t) for t in t_hist])
        head = np.interp(times, t_hist, wall)
        count = size
    cpu = time.perf_counter() - start
    exact = np.array([linear_water_hammer(np.array([1.0]), float(t), h_reservoir=0.0, v_initial=v0,
                                          valve_velocity=lambda tb: np.array([valve.velocity(float(s))
                                                                              for s in tb]))[0][0]
                      for t in times])
    l1 = float(np.mean(np.abs(head - exact)) / v0)
    return CaseResult("valve", method, count, l1, cpu, times, head[None], exact[None], [], [], trajectory,
                      {"max_error": float(np.max(np.abs(head - exact)) / v0), **diagnostics})


def head_rise_and_period(times: np.ndarray, head: np.ndarray, v0: float, t0: float) -> tuple[float, float]:
    """Joukowsky rise ``mean(h)/v0`` over ``(t0 + 0.2, t0 + 1.8)`` (the first plateau) and the period:
    the mean spacing of the upward crossings of the mean head ``h = 0`` (from ``h < 0`` to ``h > 0``,
    located by linear interpolation between samples; NaN with fewer than two crossings). The samples
    must reach into the plateau."""
    plateau = (times > t0 + 0.2) & (times < t0 + 1.8)
    if not plateau.any():
        raise InvalidArgumentError(f"the head history (t up to {np.max(times, initial=0.0):g}) holds no sample in "
                                   f"the first plateau (t0 + 0.2, t0 + 1.8) = ({t0 + 0.2:g}, {t0 + 1.8:g})")
    rise = float(np.mean(head[plateau]) / v0)
    up = np.flatnonzero((head[:-1] < 0.0) & (head[1:] >= 0.0))
    crossings = times[up] - head[up] * (times[up + 1] - times[up]) / (head[up + 1] - head[up])
    period = float(np.mean(np.diff(crossings))) if crossings.size >= 2 else float("nan")
    return rise, period


def front_width(times: np.ndarray, head: np.ndarray) -> float:
    """Longest time the normalised head ``h/v0`` spends strictly between the plateaus (``|h| < 0.9``)
    after ``t = 0.2``: zero for a sharp front, several cell-crossing times for a smeared one."""
    inside = (np.abs(head) < 0.9) & (times > 0.2)
    longest = run = 0
    for flag in inside:
        run = run + 1 if flag else 0
        longest = max(longest, run)
    return float(longest * (times[1] - times[0]))


def _run_two_reservoirs(case: str, method: str, size: int, *, friction: float, initial: tuple[float, float],
                        left: HeadBoundary, right: HeadBoundary, t_end: float, exact, record: int,
                        samples: int) -> CaseResult:
    """Linear water hammer with friction between two head boundaries from ``h = h_i (1 - x)``, ``v = v_i``."""
    method = check_choice("method", method, METHODS)
    size = check_integer("size", size, minimum=4)
    system = LinearAcousticSystem(check_real("friction", friction, low=0.0, low_open=True))
    h_i, v_i = initial
    start = time.perf_counter()
    trajectory = None
    if method == "cpm":
        solver = SystemCPM.from_profile(system, lambda x: h_i * (1.0 - x), lambda x: v_i + 0.0 * x, x_left=0.0,
                                        x_right=1.0, count=size, add_spacing=1.0 / (size - 1), left=left,
                                        right=right)
        trajectory = SystemTrajectory() if record else None
        solver.run(np.linspace(0.0, t_end, record + 1)[1:] if record else [t_end], trajectory)
        x = (np.arange(samples) + 0.5) / samples
        h, v = solver.evaluate(x)
        count = solver.particle_count()
    else:
        result = solve_fv(SystemFVLaw(system), lambda x: np.array([h_i * (1.0 - x), v_i + 0.0 * x]), x_left=0.0,
                          x_right=1.0, cells=size, t_end=t_end, scheme=method,
                          left=lambda w, t: reservoir_ghost(left.head(t))(w, t),
                          right=lambda w, t: reservoir_ghost(right.head(t), at_left=False)(w, t))
        x, (h, v) = result.centres, result.primitive
        count = size
    cpu = time.perf_counter() - start
    he, ve = exact(x)
    l1 = float(np.mean(np.abs(h - he) + np.abs(v - ve)))
    return CaseResult(case, method, count, l1, cpu, x, np.array([h, v]), np.array([he, ve]), [], [], trajectory)


def run_forced(method: str, size: int, *, h0: float = 1.0, friction: float = 1.0, amplitude: float = 0.1,
               omega: float = math.pi, t_end: float = 30.0, record: int = 0, samples: int = 4000) -> CaseResult:
    """Hwang's slide "Periodic Forcing": linear water hammer with friction, ``h(x, 0) = h0 (1 - x)``,
    ``v(x, 0) = v0 = h0/lambda`` (the steady state), ``h(0, t) = h0 + a0 sin(omega t)``, ``h(1, t) = 0``.
    Compared at ``t_end`` (transients decayed as ``e^{-lambda t/2}``) with :func:`forced_response`;
    L1 of ``h`` and ``v`` over ``[0, 1]``. CPM: ``size`` particles per family, ``add_spacing = 1/(size-1)``,
    CFL 0.5, the seed's exponential friction update along the paths; FV: reservoir wall states."""
    return _run_two_reservoirs(
        "forced", method, size, friction=friction, initial=(h0, h0 / friction),
        left=periodic_head(h0, amplitude, omega), right=constant_head(0.0), t_end=t_end, record=record,
        samples=samples, exact=lambda x: forced_response(x, t_end, h0=h0, friction=friction, amplitude=amplitude,
                                                        omega=omega))


def run_startup(method: str, size: int, *, h0: float = 1.0, friction: float = 1.0, t0: float = 0.1,
                t_end: float = 30.0, record: int = 0, samples: int = 4000) -> CaseResult:
    """Hwang's slide "Start-up and Evolution to Steady State": ``h(x, 0) = h0``, ``v = 0``; ``h(0, t) = h0``;
    ``h(1, t) = h0`` for ``t < t0`` and 0 after; linear water hammer with friction ``lambda``, compared at
    ``t_end`` with the steady state ``h = h0 (1 - x)``, ``v = h0/lambda`` (transient ~ ``e^{-lambda t/2}``)."""
    t0 = check_real("t0", t0, low=0.0, low_open=True)
    outlet = HeadBoundary(lambda t: h0 if t < t0 else 0.0, (t0,))
    return _run_two_reservoirs(
        "startup", method, size, friction=friction, initial=(0.0, 0.0), left=constant_head(h0), right=outlet,
        t_end=t_end, record=record, samples=samples,
        exact=lambda x: (h0 * (1.0 - x), np.full_like(x, h0 / friction)))


def valve_table(runs, *, v0: float, t_end: float, system: str = "linear", closure_time: float = 0.0,
                t0: float = 0.1) -> tuple[pd.DataFrame, dict[tuple[str, int], CaseResult]]:
    """Run :func:`run_valve` for each ``(method, size)``; tabulate L1, max error (whole run and before the
    first reflection returns), maximum head, Joukowsky rise, period, front width and CPU time (head
    sampled every 0.01)."""
    rows = []
    results = {}
    for method, n in runs:
        r = run_valve(method, n, v0=v0, t_end=t_end, sample_interval=0.01, system=system,
                      closure_time=closure_time, t0=t0)
        rise, period = head_rise_and_period(r.x, r.solution[0], v0, t0)
        error = np.abs(r.solution[0] - r.exact[0]) / v0
        rows.append({"method": method, "N": n, "size (final)": r.size, "L1/v0": r.l1,
                     "max error/v0": r.extra["max_error"],
                     "max error/v0, t < t0 + 2": float(error[r.x < t0 + 2.0].max()),
                     "max head/v0": float(np.max(r.solution[0]) / v0),
                     "exact max head/v0": float(np.max(r.exact[0]) / v0), "rise/v0": rise, "period": period,
                     "front width (time)": front_width(r.x, r.solution[0] / v0), "CPU s": r.cpu_seconds})
        results[(method, n)] = r
    return pd.DataFrame(rows), results
