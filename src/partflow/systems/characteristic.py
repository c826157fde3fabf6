"""Hyperbolic systems in characteristic form, shared by the CPM and the finite-volume schemes (Hwang's
slides "Governing Equations (2)" to "Characteristic Analyses (3)" and "Shock Particle (1)").

A system with ``m`` families exposes its Riemann invariants ``W`` (row ``k`` belongs to
family ``k``, ordered by increasing speed), the speeds ``lambda_k(W)``, the source along the
path, the conservation form ``U_t + F(U)_x = S`` (for shock particles and the finite-volume
schemes), the middle states of a Riemann problem (to split a discontinuity: an initial jump, or
two shock particles that meet), the kind and speed of each wave of the exact solution
(:meth:`CharacteristicSystem.wave`), the states of a shock from its incoming invariants
(:meth:`CharacteristicSystem.shock_states`: exact shock curves where the system has them) and the
wall state of a boundary Riemann problem (a shock that reaches a reservoir or a valve, a sudden
valve closure). A new system is a subclass that fills these in; :func:`solve_shock` and
:mod:`partflow.cpm.waves` work for any ``m``.

The two 2x2 systems share the seed's invariants ``w- = (h - v)/2`` (row 0) and
``w+ = (h + v)/2`` (row 1), so ``h = w+ + w-``, ``v = w+ - w-``, and the friction source
``(0, -lambda v)`` integrated along a path with the other invariant frozen gives the seed's
update ``w+^{n+1} = (w+^n - w-^n) e^{-lambda dt/2} + w-^n`` (and the mirror for ``w-``).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from partflow.errors import InvalidArgumentError, PartflowError
from partflow.exact.isothermal import (
    STATE_LIMIT,
    isothermal_boundary_state,
    isothermal_riemann,
    isothermal_shock_from_invariant,
    isothermal_wave,
)
from partflow.exact.water_hammer import linear_acoustic_riemann
from partflow.validation import check_real


class CharacteristicSystem(ABC):
    """Interface of a system the CPM and the finite-volume schemes can solve."""

    families: int = 2
    name: str = "system"
    #: the physical range of the states the system accepts: ``|h|, |v| <= state_limit``
    state_limit: float = math.inf
    #: families whose speed does not vary across their own waves: a jump there travels as a
    #: coincident particle pair and never becomes a shock particle
    linearly_degenerate: frozenset[int] = frozenset()

    def check_states(self, name: str, h: np.ndarray, v: np.ndarray) -> None:
        """Refuse states ``(h, v)`` (``name`` says whose) outside :attr:`state_limit` or not finite."""
        for label, values in (("h", h), ("v", v)):
            worst = float(np.max(np.abs(np.asarray(values, dtype=float)), initial=0.0))
            if not worst <= self.state_limit:
                raise InvalidArgumentError(f"{name}: |{label}| reaches {worst:g}; the {self.name} system accepts "
                                           f"states with |h|, |v| <= {self.state_limit:g}")

    @abstractmethod
    def invariants(self, h: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Riemann invariants ``W`` (shape ``(m, N)``) of the primitive state."""

    @abstractmethod
    def primitive(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(h, v)`` from the invariants."""

    @abstractmethod
    def speeds(self, w: np.ndarray) -> np.ndarray:
        """Characteristic speeds ``lambda_k`` (shape ``(m, N)``)."""

    @abstractmethod
    def relax(self, family: int, own: np.ndarray, others: np.ndarray, dt: float) -> np.ndarray:
        """Own invariant after ``dt`` along a path of ``family`` with the source (``others``: ``W``)."""

    @abstractmethod
    def conservative(self, h: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Conserved variables ``U``."""

    @abstractmethod
    def primitive_from_conservative(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(h, v)`` from ``U``."""

    @abstractmethod
    def flux(self, u: np.ndarray) -> np.ndarray:
        """Flux ``F(U)``."""

    @abstractmethod
    def source(self, u: np.ndarray) -> np.ndarray:
        """Source of the conservation form."""

    @abstractmethod
    def upwind_flux(self, u_left: np.ndarray, u_right: np.ndarray) -> np.ndarray:
        """First-order upwind (Roe) numerical flux between cell states."""

    @abstractmethod
    def riemann_middle(self, h_left: float, v_left: float, h_right: float,
                       v_right: float) -> list[tuple[float, float]]:
        """States between the waves of a Riemann problem: ``m - 1`` ``(h, v)`` pairs."""

    @abstractmethod
    def boundary_state(self, h_inside: float, v_inside: float, *, at_left: bool, head: float | None = None,
                       velocity: float | None = None) -> tuple[float, float]:
        """Boundary Riemann problem: the ``(h, v)`` at the wall reached from the interior state by one
        wave of the entering family and satisfying the imposed ``head`` or ``velocity``."""

    def shock_states(self, family: int, w_left: np.ndarray, w_right: np.ndarray,
                     sigma_guess: float) -> tuple[np.ndarray, np.ndarray, float]:
        """States and speed of a ``family``-shock from its incoming invariants (the outgoing ones are
        replaced): by default the Newton solve :func:`solve_shock` from ``sigma_guess``; a system with
        explicit shock curves overrides this with them."""
        return solve_shock(self, family, w_left, w_right, sigma_guess)

    @abstractmethod
    def wave(self, family: int, h_left: float, v_left: float, h_right: float,
             v_right: float) -> tuple[str, float | None]:
        """Kind (``"shock"``, ``"rarefaction"`` or ``"contact"``) and speed (``None`` unless a shock)
        of the ``family``-wave of the exact Riemann solution that joins two states on one of its wave
        curves."""


class WaterHammerSystem(CharacteristicSystem):
    """Common part of the seed's systems: ``w+- = (h +- v)/2`` and friction ``lambda``."""

    def __init__(self, friction: float = 0.0) -> None:
        self.friction = check_real("friction", friction, low=0.0)

    def invariants(self, h: np.ndarray, v: np.ndarray) -> np.ndarray:
        h = np.asarray(h, dtype=float)
        v = np.asarray(v, dtype=float)
        return np.array([0.5 * (h - v), 0.5 * (h + v)])

    def primitive(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return w[1] + w[0], w[1] - w[0]

    def relax(self, family: int, own: np.ndarray, others: np.ndarray, dt: float) -> np.ndarray:
        other = others[1 - family]
        return (own - other) * math.exp(-0.5 * self.friction * dt) + other


class IsothermalSystem(WaterHammerSystem):
    """Hwang's slide "Governing Equations (2)": ``h_t + v h_x + v_x = 0``, ``v_t + v v_x + h_x = -lambda v``;
    speeds ``v -+ 1``; ``U = (e^h, e^h v)``, ``F = (e^h v, e^h v^2 + e^h)``, ``S = (0, -lambda e^h v)``."""

    name = "isothermal"
    state_limit = STATE_LIMIT  # partflow.exact.isothermal.STATE_LIMIT: log density and Mach number

    def speeds(self, w: np.ndarray) -> np.ndarray:
        v = w[1] - w[0]
        return np.array([v - 1.0, v + 1.0])

    def conservative(self, h: np.ndarray, v: np.ndarray) -> np.ndarray:
        rho = np.exp(h)
        return np.array([rho, rho * v])

    def primitive_from_conservative(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.log(u[0]), u[1] / u[0]

    def flux(self, u: np.ndarray) -> np.ndarray:
        return np.array([u[1], u[1] * u[1] / u[0] + u[0]])

    def source(self, u: np.ndarray) -> np.ndarray:
        return np.array([np.zeros_like(u[0]), -self.friction * u[1]])

    def upwind_flux(self, u_left: np.ndarray, u_right: np.ndarray) -> np.ndarray:
        """Roe flux with Roe-averaged ``v^ = (sqrt(rho_L) v_L + sqrt(rho_R) v_R)/(sqrt(rho_L) + sqrt(rho_R))``,
        eigenvalues ``v^ -+ 1``, eigenvectors ``(1, v^ -+ 1)`` and Harten's entropy fix."""
        sl, sr = np.sqrt(u_left[0]), np.sqrt(u_right[0])
        vl, vr = u_left[1] / u_left[0], u_right[1] / u_right[0]
        vhat = (sl * vl + sr * vr) / (sl + sr)
        d = u_right - u_left
        alpha2 = 0.5 * (d[1] - (vhat - 1.0) * d[0])
        alpha1 = d[0] - alpha2
        out = 0.5 * (self.flux(u_left) + self.flux(u_right))
        for alpha, lam, lam_l, lam_r in ((alpha1, vhat - 1.0, vl - 1.0, vr - 1.0),
                                         (alpha2, vhat + 1.0, vl + 1.0, vr + 1.0)):
            delta = np.maximum(0.0, np.maximum(lam - lam_l, lam_r - lam))
            a = np.abs(lam)
            a = np.where(a < delta, 0.5 * (lam * lam + delta * delta) / np.where(delta > 0, delta, 1.0), a)
            out[0] -= 0.5 * a * alpha
            out[1] -= 0.5 * a * alpha * lam
        return out

    def riemann_middle(self, h_left: float, v_left: float, h_right: float,
                       v_right: float) -> list[tuple[float, float]]:
        solution = isothermal_riemann(h_left, v_left, h_right, v_right)
        return [(solution.h_star, solution.v_star)]

    def boundary_state(self, h_inside: float, v_inside: float, *, at_left: bool, head: float | None = None,
                       velocity: float | None = None) -> tuple[float, float]:
        """The exact wave curves (:func:`~partflow.exact.isothermal.isothermal_boundary_state`)."""
        return isothermal_boundary_state(h_inside, v_inside, side="left" if at_left else "right", head=head,
                                         velocity=velocity)

    def wave(self, family: int, h_left: float, v_left: float, h_right: float,
             v_right: float) -> tuple[str, float | None]:
        """The exact wave curves (:func:`~partflow.exact.isothermal.isothermal_wave`)."""
        return isothermal_wave(family, h_left, v_left, h_right, v_right)

    def shock_states(self, family: int, w_left: np.ndarray, w_right: np.ndarray,
                     sigma_guess: float) -> tuple[np.ndarray, np.ndarray, float]:
        """The exact shock curve (:func:`~partflow.exact.isothermal.isothermal_shock_from_invariant`):
        the state ahead (left of a 1-shock, right of a 2-shock) and the own invariant behind it are
        incoming; the other invariant behind it and the speed follow. No iteration from a guess, so no
        wrong branch and no singular Jacobian (``sigma_guess`` is not needed)."""
        wl = np.array(w_left, dtype=float)
        wr = np.array(w_right, dtype=float)
        ahead, behind = (wl, wr) if family == 0 else (wr, wl)
        (h_a,), (v_a,) = self.primitive(ahead[:, None])
        h_b, v_b, sigma = isothermal_shock_from_invariant(float(h_a), float(v_a), float(behind[family]), family)
        behind[1 - family] = self.invariants(np.array([h_b]), np.array([v_b]))[1 - family, 0]
        return wl, wr, sigma


class LinearAcousticSystem(WaterHammerSystem):
    """Linear water hammer (seed system with ``|v| << 1``): ``h_t + v_x = 0``, ``v_t + h_x = -lambda v``;
    speeds ``-+1``; ``U = (h, v)``, ``F = (v, h)``. Both families are linearly degenerate, so a jump
    travels as a coincident particle pair and never forms a shock particle."""

    name = "linear-acoustic"
    #: the model holds for ``|v| << 1`` (velocities in units of the wave speed); the bound only keeps
    #: products of two states (the schemes' squares) finite
    state_limit = 1e150
    linearly_degenerate = frozenset({0, 1})

    def speeds(self, w: np.ndarray) -> np.ndarray:
        return np.array([-np.ones_like(w[0]), np.ones_like(w[1])])

    def conservative(self, h: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array([np.asarray(h, dtype=float), np.asarray(v, dtype=float)])

    def primitive_from_conservative(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return u[0], u[1]

    def flux(self, u: np.ndarray) -> np.ndarray:
        return np.array([u[1], u[0]])

    def source(self, u: np.ndarray) -> np.ndarray:
        return np.array([np.zeros_like(u[0]), -self.friction * u[1]])

    def upwind_flux(self, u_left: np.ndarray, u_right: np.ndarray) -> np.ndarray:
        """Exact upwinding ``F = (F_L + F_R)/2 - |A| (U_R - U_L)/2`` with ``|A| = I``."""
        return 0.5 * (self.flux(u_left) + self.flux(u_right)) - 0.5 * (u_right - u_left)

    def riemann_middle(self, h_left: float, v_left: float, h_right: float,
                       v_right: float) -> list[tuple[float, float]]:
        return [linear_acoustic_riemann(h_left, v_left, h_right, v_right)]

    def wave(self, family: int, h_left: float, v_left: float, h_right: float,
             v_right: float) -> tuple[str, float | None]:
        """Both families are linearly degenerate: every wave is a contact at speed ``-+1``."""
        return "contact", None

    def boundary_state(self, h_inside: float, v_inside: float, *, at_left: bool, head: float | None = None,
                       velocity: float | None = None) -> tuple[float, float]:
        """The leaving invariant is kept (``w-`` at the left end, ``w+`` at the right end) and the
        entering one follows from ``h = w+ + w-`` or ``v = w+ - w-`` (Hwang's slide "Boundary Condition")."""
        if (head is None) == (velocity is None):
            raise InvalidArgumentError("give exactly one of head and velocity")
        w_out = 0.5 * (check_real("h_inside", h_inside) + (-1.0 if at_left else 1.0) * check_real("v_inside", v_inside))
        if head is not None:
            w_in = check_real("head", head) - w_out
        else:
            w_in = (1.0 if at_left else -1.0) * check_real("velocity", velocity) + w_out
        w_minus, w_plus = (w_out, w_in) if at_left else (w_in, w_out)
        return w_plus + w_minus, w_plus - w_minus


def rankine_hugoniot_residual(system: CharacteristicSystem, w_left: np.ndarray, w_right: np.ndarray,
                              sigma: float) -> np.ndarray:
    """``sigma (U_L - U_R) - (F(U_L) - F(U_R))`` (Hwang's slide "Shock Particle (1)")."""
    ul = system.conservative(*system.primitive(w_left))
    ur = system.conservative(*system.primitive(w_right))
    return sigma * (ul - ur) - (system.flux(ul) - system.flux(ur))


def relative_rankine_hugoniot_residual(system: CharacteristicSystem, w_left: np.ndarray, w_right: np.ndarray,
                                       sigma: float) -> float:
    """:func:`rankine_hugoniot_residual` relative to the size of its terms,
    ``max_c |r_c| / (|sigma| (|U_L,c| + |U_R,c|) + |F_L,c| + |F_R,c|)`` (one state per argument)."""
    w = np.array([np.asarray(w_left, dtype=float), np.asarray(w_right, dtype=float)]).T
    u = system.conservative(*system.primitive(w))
    scale = abs(sigma) * np.abs(u).sum(axis=1) + np.abs(system.flux(u)).sum(axis=1)
    residual = np.abs(rankine_hugoniot_residual(system, w[:, :1], w[:, 1:], sigma)[:, 0])
    return float(np.max(residual / np.where(scale > 0.0, scale, 1.0)))


def solve_shock(system: CharacteristicSystem, family: int, w_left: np.ndarray, w_right: np.ndarray,
                sigma_guess: float, *, iterations: int = 30) -> tuple[np.ndarray, np.ndarray, float]:
    """States and speed of a ``family``-shock from its incoming invariants.

    By Lax's condition the invariants of families ``j >= family`` on the left and ``j <= family``
    on the right run into the shock and are known; those of ``j < family`` on the left and
    ``j > family`` on the right leave it. The ``m - 1`` outgoing values and ``sigma`` solve the
    ``m`` Rankine-Hugoniot equations by Newton's method (finite-difference Jacobian), to
    round-off. Returns ``(w_left, w_right, sigma)``.
    """
    m = system.families
    wl = np.array(w_left, dtype=float)
    wr = np.array(w_right, dtype=float)
    unknown = [("L", j) for j in range(family)] + [("R", j) for j in range(family + 1, m)]

    def assemble(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        left, right = wl.copy(), wr.copy()
        for (side, j), value in zip(unknown, z[:-1], strict=True):
            (left if side == "L" else right)[j] = value
        return left, right

    z = np.array([(wr if side == "L" else wl)[j] for side, j in unknown] + [sigma_guess])
    for _ in range(iterations):
        left, right = assemble(z)
        residual = rankine_hugoniot_residual(system, left[:, None], right[:, None], z[-1])[:, 0]
        scale = 1.0 + np.max(np.abs(z))
        if np.max(np.abs(residual)) <= 4e-16 * scale * (1.0 + np.max(np.abs(system.flux(
                system.conservative(*system.primitive(left[:, None])))))):
            break
        jac = np.empty((m, m))
        for c in range(m):
            step = 1e-7 * (1.0 + abs(z[c]))
            zp = z.copy()
            zp[c] += step
            lp, rp = assemble(zp)
            jac[:, c] = (rankine_hugoniot_residual(system, lp[:, None], rp[:, None], zp[-1])[:, 0]
                         - residual) / step
        try:
            z = z - np.linalg.solve(jac, residual)
        except np.linalg.LinAlgError:
            raise PartflowError(f"singular Rankine-Hugoniot Jacobian for a {family}-shock") from None
    left, right = assemble(z)
    return left, right, float(z[-1])


def satisfies_lax(system: CharacteristicSystem, family: int, w_left: np.ndarray, w_right: np.ndarray,
                  sigma: float) -> bool:
    """Lax entropy condition ``lambda_k(L) > sigma > lambda_k(R)`` for a ``k = family`` shock."""
    lam_l = system.speeds(np.asarray(w_left, dtype=float)[:, None])[family, 0]
    lam_r = system.speeds(np.asarray(w_right, dtype=float)[:, None])[family, 0]
    return bool(lam_l > sigma > lam_r)
