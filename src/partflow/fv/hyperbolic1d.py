"""First-order upwind (UD) and second-order Van Leer (MUSCL) finite-volume schemes in 1-D.

The references of the seed's "Valve Action (3)" slide (UD, Van Leer, Present) for
``U_t + F(U)_x = S`` on ``N`` uniform cells:
``U_i^{n+1} = U_i^n - dt/dx (F_{i+1/2} - F_{i-1/2}) + dt S(U_i^n)``.
*UD*: ``F_{i+1/2} = F^up(U_i, U_{i+1})`` (Godunov flux for scalar laws, Roe flux for systems),
forward Euler. *Van Leer*: the characteristic variables (``u`` itself for scalar laws, the Riemann
invariants for systems) are reconstructed linearly in each cell with the Van Leer limited slope
``s_i = (a b + |a b|)/(a + b)`` (``a, b`` the one-sided differences, ``s = 0`` where they differ
in sign), the same upwind flux is applied to the face values, and
time advances with the two-stage SSP Runge-Kutta (Heun) method. ``dt = CFL dx / max |lambda|``.
Boundaries use two ghost cells: periodic, transmissive, or a rule giving the wall state from the
interior state extrapolated to the wall and the time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError, SimulationBlowUpError
from partflow.progress import report
from partflow.systems.characteristic import CharacteristicSystem
from partflow.systems.scalar import ScalarLaw
from partflow.validation import check_choice, check_finite_array, check_integer, check_real

GhostRule = Callable[[np.ndarray, float], np.ndarray]


class ScalarFVLaw:
    """Scalar law for the FV schemes: Godunov's flux for the convex ``f`` of :class:`ScalarLaw`."""

    components = 1

    def __init__(self, law: ScalarLaw) -> None:
        self.law = law

    def conservative(self, w: np.ndarray) -> np.ndarray:
        return w

    def primitive(self, u: np.ndarray) -> np.ndarray:
        return u

    def max_speed(self, u: np.ndarray) -> float:
        return float(np.max(np.abs(self.law.characteristic_speed(u[0]))))

    def to_characteristic(self, w: np.ndarray) -> np.ndarray:
        return w

    def from_characteristic(self, c: np.ndarray) -> np.ndarray:
        return c

    def numerical_flux(self, ul: np.ndarray, ur: np.ndarray) -> np.ndarray:
        """Linear: upwind ``a u_L`` or ``a u_R``; Burgers: ``max(f(max(u_L, 0)), f(min(u_R, 0)))``."""
        if self.law.name == "linear":
            return self.law.speed * (ul if self.law.speed >= 0 else ur)
        return np.maximum(0.5 * np.maximum(ul, 0.0) ** 2, 0.5 * np.minimum(ur, 0.0) ** 2)

    def source(self, u: np.ndarray) -> np.ndarray:
        return np.zeros_like(u)


class SystemFVLaw:
    """A :class:`CharacteristicSystem` for the FV schemes; primitive variables ``(h, v)``."""

    components = 2

    def __init__(self, system: CharacteristicSystem) -> None:
        self.system = system

    def conservative(self, w: np.ndarray) -> np.ndarray:
        return self.system.conservative(w[0], w[1])

    def primitive(self, u: np.ndarray) -> np.ndarray:
        return np.array(self.system.primitive_from_conservative(u))

    def max_speed(self, u: np.ndarray) -> float:
        h, v = self.system.primitive_from_conservative(u)
        return float(np.max(np.abs(self.system.speeds(self.system.invariants(h, v)))))

    def to_characteristic(self, w: np.ndarray) -> np.ndarray:
        """Riemann invariants of the primitive states: the variables Van Leer limits."""
        return self.system.invariants(w[0], w[1])

    def from_characteristic(self, c: np.ndarray) -> np.ndarray:
        return np.array(self.system.primitive(c))

    def numerical_flux(self, ul: np.ndarray, ur: np.ndarray) -> np.ndarray:
        return self.system.upwind_flux(ul, ur)

    def source(self, u: np.ndarray) -> np.ndarray:
        return self.system.source(u)


FVLaw = ScalarFVLaw | SystemFVLaw


@dataclass
class FVResult:
    """Cell centres, primitive cell averages (shape ``(m, N)``) at ``time``, step count."""

    centres: np.ndarray
    primitive: np.ndarray
    time: float
    steps: int
    history: list[tuple[float, np.ndarray]]


def _van_leer_slope(w: np.ndarray) -> np.ndarray:
    a = w[:, 1:-1] - w[:, :-2]
    b = w[:, 2:] - w[:, 1:-1]
    prod = a * b
    denom = np.where(a + b == 0.0, 1.0, a + b)
    return np.where(prod > 0.0, 2.0 * prod / denom, 0.0)


def solve_fv(law: FVLaw, initial: Callable[[np.ndarray], np.ndarray], *, x_left: float, x_right: float,
             cells: int, t_end: float, scheme: str = "vanleer", cfl: float = 0.8,
             left: GhostRule | None = None, right: GhostRule | None = None, periodic: bool = False,
             probe_cell: int | None = None) -> FVResult:
    """Solve from the primitive ``initial(x)`` (shape ``(m, N)``) to ``t_end``.

    ``left(w_wall, t)``/``right(w_wall, t)`` return the primitive state at the wall (shape ``(m,)``)
    given the interior state extrapolated to the wall (nearest cell for UD; for Van Leer the wall
    cell plus half its Van Leer limited slope from the three nearest cells); UD uses it in both
    ghost cells, Van Leer mirrors the interior through it (second order); ``None`` copies the
    nearest cell (transmissive). At least 3 cells are needed.
    ``probe_cell`` stores ``(t, primitive state of that cell)`` after every step in ``history``.
    """
    xl = check_real("x_left", x_left)
    xr = check_real("x_right", x_right)
    if xl >= xr:
        raise InvalidArgumentError(f"x_left = {x_left} must be below x_right = {x_right}")
    n = check_integer("cells", cells, minimum=3)
    t_end = check_real("t_end", t_end, low=0.0)
    scheme = check_choice("scheme", scheme, ("upwind", "vanleer"))
    cfl = check_real("cfl", cfl, low=0.0, high=1.0, low_open=True)
    dx = (xr - xl) / n
    centres = xl + dx * (np.arange(n) + 0.5)
    w0 = check_finite_array("initial(x)", np.atleast_2d(np.asarray(initial(centres), dtype=float)),
                            shape=(law.components, n))
    u = law.conservative(w0)

    def padded(w: np.ndarray, t: float) -> np.ndarray:
        if periodic:
            return np.concatenate([w[:, -2:], w, w[:, :2]], axis=1)
        ends = []
        for rule, inner in ((left, w[:, :3]), (right, w[:, -1:-4:-1])):
            if rule is None:
                ends.append((inner[:, 0], inner[:, 0]))
                continue
            estimate = inner[:, 0]
            if scheme == "vanleer":  # limited one-sided slope of the wall cell, pointing at the wall
                estimate = inner[:, 0] + 0.5 * _van_leer_slope(inner[:, ::-1])[:, 0]
            wall = np.asarray(rule(estimate, t), dtype=float)
            if scheme == "upwind":
                ends.append((wall, wall))
            else:  # mirror through the wall state: the reconstructed face value is the wall state
                ends.append((2.0 * wall - inner[:, 0], 2.0 * wall - inner[:, 1]))
        (l1, l2), (r1, r2) = ends
        return np.concatenate([l2[:, None], l1[:, None], w, r1[:, None], r2[:, None]], axis=1)

    def rate(u: np.ndarray, t: float) -> np.ndarray:
        w = padded(law.primitive(u), t)
        if scheme == "upwind":
            wl, wr = w[:, 1:-2], w[:, 2:-1]
        else:
            c = law.to_characteristic(w)
            slope = _van_leer_slope(c)
            wl = law.from_characteristic(c[:, 1:-2] + 0.5 * slope[:, :-1])
            wr = law.from_characteristic(c[:, 2:-1] - 0.5 * slope[:, 1:])
        flux = law.numerical_flux(law.conservative(wl), law.conservative(wr))
        return -(flux[:, 1:] - flux[:, :-1]) / dx + law.source(u)

    t = 0.0
    steps = 0
    history: list[tuple[float, np.ndarray]] = []
    probe = None if probe_cell is None else check_integer("probe_cell", probe_cell, minimum=0, maximum=n - 1)
    while t < t_end - 1e-13 * max(1.0, t_end):
        dt = min(cfl * dx / max(law.max_speed(u), 1e-12), t_end - t)
        if scheme == "upwind":
            u = u + dt * rate(u, t)
        else:
            stage = u + dt * rate(u, t)
            u = 0.5 * (u + stage + dt * rate(stage, t + dt))
        t += dt
        steps += 1
        report(t)
        if not np.all(np.isfinite(u)):
            raise SimulationBlowUpError(f"non-finite cell average at t = {t:g}", step=steps, time=t)
        if probe is not None:
            history.append((t, law.primitive(u)[:, probe].copy()))
    return FVResult(centres, law.primitive(u), t, steps, history)
