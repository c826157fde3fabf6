"""A smooth hump that steepens into a shock (isothermal system, free ends on ``[0, 1]``), for CPM,
UD and Van Leer: before it breaks against the exact simple wave
(:func:`~partflow.exact.simple_wave.isothermal_simple_wave`), after it against a fine Van Leer
reference, since no exact solution is known there.

Data: ``w- = 0``, ``w+ = hump(x)`` with amplitude ``0.5``, centre ``0.3`` and half-width ``0.2``
(so ``h = v = w+``); it breaks at ``t_b = 1/max(-w+')`` and its front, moving at ``1`` to ``1.5``,
stays inside ``[0, 1]`` until ``t = 0.35``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from partflow.cases.cpm_scalar import CaseResult
from partflow.cases.cpm_systems import SystemSetup, run_system_case
from partflow.exact.simple_wave import hump, hump_breaking_time, isothermal_simple_wave
from partflow.fv.hyperbolic1d import SystemFVLaw, solve_fv
from partflow.systems.characteristic import IsothermalSystem
from partflow.validation import check_integer, check_real

HUMP = {"amplitude": 0.5, "centre": 0.3, "half_width": 0.2}
#: last time at which no wave of the hump has reached an end of [0, 1]
HUMP_LAST_TIME = 0.35


def hump_breaking() -> float:
    """Breaking time of the study's hump."""
    return hump_breaking_time(amplitude=HUMP["amplitude"], half_width=HUMP["half_width"])


def _initial(x: np.ndarray) -> np.ndarray:
    return hump(x, **HUMP)


def hump_reference(cells: int, t_end: float) -> Callable[[np.ndarray, float], tuple[np.ndarray, np.ndarray]]:
    """Van Leer on ``cells`` cells from the hump to ``t_end``: ``(h, v)`` linearly interpolated between
    cell centres (second order where the solution is smooth)."""
    n = check_integer("cells", cells, minimum=4)
    t_end = check_real("t_end", t_end, low=0.0, low_open=True, high=HUMP_LAST_TIME)
    result = solve_fv(SystemFVLaw(IsothermalSystem()), lambda x: np.array([_initial(x), _initial(x)]), x_left=0.0,
                      x_right=1.0, cells=n, t_end=t_end, scheme="vanleer")
    centres, (h, v) = result.centres, result.primitive

    def sample(x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        return np.interp(x, centres, h), np.interp(x, centres, v)

    return sample


def run_hump(method: str, size: int, *, t_end: float, reference: Callable | None = None, record: int = 0,
             samples: int = 20_000) -> CaseResult:
    """The hump with CPM (``size`` particles per family, :func:`~partflow.cases.cpm_systems.run_system_case`)
    or UD / Van Leer (``size`` cells) to ``t_end``, against the exact simple wave before breaking or
    ``reference`` (``(x, t) -> (h, v)``, e.g. :func:`hump_reference`) after it."""
    t_end = check_real("t_end", t_end, low=0.0, low_open=True, high=HUMP_LAST_TIME)
    if reference is None:
        def exact(x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
            return isothermal_simple_wave(x, t, **HUMP)
    else:
        exact = reference
    setup = SystemSetup(IsothermalSystem(), _initial, _initial, exact, lambda t: [])
    return run_system_case("hump", method, size, setup, t_end=t_end, samples=samples, record=record)[0]
