"""CPM for the LWR traffic model (Hwang's slide "Traffic flow (LWR model)"): the Burgers CPM on the
characteristic speed ``w = f'(rho) = u_max (1 - 2 rho/rho_max)``, mapped back to the density.

With the Greenshields flux ``w`` obeys Burgers' law ``w_t + (w^2/2)_x = 0`` exactly, shocks included
(derivation in :mod:`partflow.systems.traffic`), so :class:`TrafficCPM` runs
:class:`partflow.cpm.scalar.ScalarCPM` with ``BURGERS`` on ``w`` and converts: particles carry
``rho = rho_max (u_max - w)/(2 u_max)``, a shock particle ``(x_s, w_L, w_R)`` is the density jump
``(x_s, rho_L, rho_R)`` moving at ``(w_L + w_R)/2 = (f(rho_L) - f(rho_R))/(rho_L - rho_R)``, the
piecewise-linear interpolant in ``w`` is piecewise linear in ``rho``, and a boundary that lets vehicles in
at density ``rho_B`` is the Burgers inflow of ``w(rho_B)`` (entering where ``w(rho_B)`` points inwards:
``rho_B < rho_max/2`` at the left end, ``rho_B > rho_max/2`` at the right end).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from partflow.cpm.impl.interpolation import integrate_nodes
from partflow.cpm.scalar import ScalarCPM, ScalarCPMStats, Trajectory, sample_particles
from partflow.errors import InvalidArgumentError
from partflow.systems.scalar import BURGERS
from partflow.systems.traffic import GreenshieldsLaw
from partflow.validation import check_real


class TrafficCPM:
    """LWR on ``[x_left, x_right]`` by the Burgers CPM on ``w``; ``density0`` gives the initial density,
    ``jumps`` its discontinuities (a jump up is a shock particle, a jump down opens a fan),
    ``inflow_left``/``inflow_right`` the density of the vehicles entering at an end (``None``: free end).
    ``add_spacing`` defaults to twice the initial spacing ``(x_right - x_left)/(count - 1)``; the remaining
    keywords are those of :class:`~partflow.cpm.scalar.ScalarCPM`."""

    def __init__(self, law: GreenshieldsLaw, density0: Callable[[np.ndarray], np.ndarray], *, x_left: float,
                 x_right: float, count: int, jumps: Sequence[float] = (), inflow_left: float | None = None,
                 inflow_right: float | None = None, add_spacing: float | None = None, **options: object) -> None:
        if not isinstance(law, GreenshieldsLaw):
            raise InvalidArgumentError(f"law must be a GreenshieldsLaw, got {law!r}")
        self.law = law

        def speed0(x: np.ndarray) -> np.ndarray:
            return law.characteristic_speed(law.check_density("initial density", density0(x)))

        x, w, shocks = sample_particles(BURGERS, speed0, x_left, x_right, count, jumps=jumps)
        inflow = {}
        for name, rho in (("inflow_left", inflow_left), ("inflow_right", inflow_right)):
            if rho is not None:
                inflow[name] = float(law.characteristic_speed(law.check_density(name, check_real(name, rho)))[0])
        spacing = (float(x_right) - float(x_left)) / (count - 1)
        self.solver = ScalarCPM(BURGERS, x, w, x_left=x_left, x_right=x_right,
                                add_spacing=2.0 * spacing if add_spacing is None else add_spacing,
                                shocks=shocks, **inflow, **options)  # type: ignore[arg-type]

    @property
    def time(self) -> float:
        return self.solver.time

    @property
    def n(self) -> int:
        """Particles, shock particles included."""
        return self.solver.n

    @property
    def stats(self) -> ScalarCPMStats:
        return self.solver.stats

    @property
    def positions(self) -> np.ndarray:
        return self.solver.positions

    @property
    def is_shock(self) -> np.ndarray:
        return self.solver.is_shock

    @property
    def dt_max(self) -> float:
        return self.solver.dt_max

    @property
    def densities(self) -> np.ndarray:
        """Densities of the regular particles (``nan`` at shock particles)."""
        return self.law.density_from_speed(self.solver.values)

    def advance(self, t_end: float) -> None:
        self.solver.advance(t_end)

    def run(self, times: Sequence[float], trajectory: Trajectory | None = None) -> None:
        self.solver.run(times, trajectory)

    def evaluate(self, query: np.ndarray) -> np.ndarray:
        """The density of the interpolant at ``query`` (right value exactly at a shock)."""
        return self.law.density_from_speed(self.solver.evaluate(query))

    def shocks(self) -> list[tuple[float, float, float]]:
        """``(x_s, rho_L, rho_R)`` of every shock particle."""
        out = []
        for x, wl, wr in self.solver.shocks():
            rho_left, rho_right = self.law.density_from_speed(np.array([wl, wr]))
            out.append((x, float(rho_left), float(rho_right)))
        return out

    def vehicles(self, low: float | None = None, high: float | None = None) -> float:
        """``int_low^high rho dx`` of the interpolant (the whole domain by default):
        ``rho_max (u_max (high - low) - int w dx)/(2 u_max)``."""
        a = self.solver.x_left if low is None else check_real("low", low)
        b = self.solver.x_right if high is None else check_real("high", high, low=a)
        x, left, right = self.solver.node_values()
        integral = float(integrate_nodes(x, left, right, x.size, a, b))
        return self.law.rho_max * (self.law.u_max * (b - a) - integral) / (2.0 * self.law.u_max)
