"""Shock-interaction cases of the isothermal system for CPM, UD and Van Leer against exact solutions.

Hwang's slide "Shock Particle (1)" and "Particle Trajectory": two shocks that collide head-on, a shock that
overtakes another, and a shock that reflects at a closed end (``v = 0``) or at a reservoir
(``h = 0``). Every initial jump lies on a shock curve (:func:`~partflow.exact.isothermal_shock_partner`),
so that it emits exactly one shock; the exact solutions are in :mod:`partflow.exact.interactions`.
Domain ``[0, 1]``, free ends except the wall at ``x = 1``, no friction; ``t_end`` is after the
interaction and before any outgoing wave reaches an end.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from partflow.cases.cpm_scalar import CaseResult
from partflow.cases.cpm_systems import SystemSetup, run_system_case
from partflow.cases.cpm_water_hammer import reservoir_ghost, valve_ghost
from partflow.cpm.boundaries import Boundary, closed_end, constant_head
from partflow.exact.interactions import ShockInteraction, shock_collision, shock_reflection
from partflow.exact.isothermal import isothermal_shock_partner
from partflow.systems.characteristic import IsothermalSystem
from partflow.validation import check_choice


def _behind(ahead: tuple[float, float], h_behind: float, family: int) -> tuple[float, float]:
    return h_behind, isothermal_shock_partner(*ahead, h_behind, family)[0]


_REST = (0.0, 0.0)
_LEFT = _behind(_REST, 0.4, 1)  # a 2-shock from (0.4, 2 sinh 0.2) into the fluid at rest


@dataclass(frozen=True)
class InteractionCase:
    """A case: its exact solution, jump positions, ``t_end``, the wall (CPM condition and FV ghost
    rule) at ``x = 1`` and a description."""

    name: str
    exact: ShockInteraction
    jumps: tuple[float, ...]
    t_end: float
    description: str
    right: Boundary | None = None
    fv_right: Callable | None = None


INTERACTION_CASES: dict[str, InteractionCase] = {
    "collision": InteractionCase(
        "collision", shock_collision(_behind(_REST, 0.5, 1), _REST, _behind(_REST, 0.3, 0), 0.25, 0.75),
        (0.25, 0.75), 0.35,
        "head-on collision: (0.5, 2 sinh 0.25) | (0, 0) | (0.3, -2 sinh 0.15) with jumps at 0.25 and 0.75 emit a "
        "2-shock and a 1-shock that meet; after the collision, the Riemann problem of the outer states (two "
        "shocks)"),
    "overtaking": InteractionCase(
        "overtaking", shock_collision(_behind(_behind(_REST, 0.3, 1), 0.7, 1), _behind(_REST, 0.3, 1), _REST,
                                      0.1, 0.25),
        (0.1, 0.25), 0.5,
        "overtaking: (0.7, .) | (0.3, 2 sinh 0.15) | (0, 0), jumps at 0.1 and 0.25, two 2-shocks, the faster "
        "left one catches the right one; after: a transmitted 2-shock and a reflected 1-rarefaction"),
    "closed_end": InteractionCase(
        "closed_end", shock_reflection(_LEFT, _REST, 0.6, 1.0, velocity=0.0), (0.6,), 0.6,
        "reflection at a closed end: (0.4, 2 sinh 0.2) | (0, 0) at 0.6, v(1, t) = 0; the reflected 1-shock and "
        "the wall state are those of the mirrored Riemann problem (h, v) | (h, -v)",
        closed_end(), valve_ghost(lambda t: 0.0)),
    "reservoir": InteractionCase(
        "reservoir", shock_reflection(_LEFT, _REST, 0.6, 1.0, head=0.0), (0.6,), 0.6,
        "reflection at a reservoir: (0.4, 2 sinh 0.2) | (0, 0) at 0.6, h(1, t) = 0; the reflected wave is a "
        "1-rarefaction to the boundary state on the 1-wave curve with h = 0",
        constant_head(0.0), reservoir_ghost(0.0, at_left=False)),
}


def _piecewise(states: tuple[tuple[float, float], ...], jumps: tuple[float, ...],
               component: int) -> Callable[[np.ndarray], np.ndarray]:
    def profile(x: np.ndarray) -> np.ndarray:
        out = np.full(np.shape(x), states[0][component], dtype=float)
        for state, xj in zip(states[1:], jumps, strict=True):
            out = np.where(np.asarray(x) >= xj, state[component], out)
        return out
    return profile


def run_interaction(name: str, method: str, size: int, *, samples: int = 20_000, record: int = 0) -> CaseResult:
    """Run interaction case ``name`` with CPM (``size`` particles per family, initial jumps split exactly,
    :func:`~partflow.cases.cpm_scalar.run_system_case`) or UD / Van Leer (``size`` cells). ``extra`` of a CPM
    run: ``event_time_error`` and ``event_position_error`` (the first collision or reflection against the
    exact one), ``state_error`` (max over shock particles of ``|h - h_e| + |v - v_e|`` of both sides against
    the exact states there) and ``speed_error`` (max ``|sigma - sigma_e|`` of the outgoing shocks)."""
    case = INTERACTION_CASES[check_choice("case", name, tuple(INTERACTION_CASES))]
    exact = case.exact
    setup = SystemSetup(IsothermalSystem(), _piecewise(exact.states, case.jumps, 0),
                        _piecewise(exact.states, case.jumps, 1), exact.sample, exact.shock_positions,
                        jumps=case.jumps, right=case.right, fv_right=case.fv_right, exact_breaks=exact.breakpoints)
    result, solver = run_system_case(name, method, size, setup, t_end=case.t_end, samples=samples, record=record)
    if solver is None:
        return result
    first = solver.events[0] if solver.events else ("none", np.nan, np.nan)
    states, speeds = [], []
    for shock in solver.shocks:
        h, v = solver.system.primitive(np.array([shock.w_left, shock.w_right]).T)
        he, ve = exact.sample(np.array([shock.x - 1e-9, shock.x + 1e-9]), case.t_end)
        states.append(float(np.max(np.abs(h - he) + np.abs(v - ve))))
        speed = exact.after.shock_speeds[shock.family]
        speeds.append(np.nan if speed is None else abs(shock.sigma - speed))
    result.extra.update(event_time_error=abs(first[1] - exact.event_time),
                        event_position_error=abs(first[2] - exact.event_position),
                        state_error=max(states, default=np.nan), speed_error=max(speeds, default=np.nan),
                        collisions=solver.stats.collisions, reflections=solver.stats.reflections)
    return result
