"""Waves of a Riemann problem as CPM particles (Hwang's slide "Shock Particle (1)" and "Particle Trajectory").

A discontinuity in the invariants is split into one wave per family with the system's exact Riemann
solver (:mod:`partflow.exact`): the middle states, and for the jump of family ``k`` between
consecutive states ``W_k | W_{k+1}`` the wave's kind and speed
(:meth:`~partflow.systems.characteristic.CharacteristicSystem.wave`). A shock becomes a ``k``-shock particle
with the exact states and speed; a rarefaction or a contact becomes a coincident pair of
family-``k`` particles carrying the two values of ``w_k`` (a fan that opens as the pair separates,
or a jump of a linearly degenerate family). No Rankine-Hugoniot solve and no Lax test decide the
kind: an iterative solve started from a guess can land on the other branch of the Hugoniot locus
(a compressive wave then fails Lax and would be emitted as a fan). This serves the initial jumps, two
shock particles that meet (front tracking: the states that remain on either side form a new
Riemann problem) and a shock that reaches a wall (the boundary Riemann problem of the system).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.systems.characteristic import CharacteristicSystem, relative_rankine_hugoniot_residual
from partflow.validation import check_finite_array, check_integer

#: relative tolerance of the check that the two states of a wave lie on one of its wave curves (the
#: exact solver delivers them to round-off; this only rejects states that are not a single wave)
CURVE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Wave:
    """A ``family``-wave between the invariant vectors ``w_left`` and ``w_right``: a shock moving at
    ``sigma``, or (``sigma is None``) a coincident pair of family-``family`` particles."""

    family: int
    w_left: np.ndarray
    w_right: np.ndarray
    sigma: float | None

    @property
    def is_shock(self) -> bool:
        return self.sigma is not None


def make_wave(system: CharacteristicSystem, family: int, w_left: np.ndarray, w_right: np.ndarray) -> Wave:
    """The ``family``-wave joining ``w_left`` to ``w_right``, two states on one of its wave curves (as
    the exact Riemann and boundary solvers deliver them): a shock particle with the exact speed if
    the exact solution's wave is a shock, otherwise a pair. States that are not joined by a single
    wave (a Rankine-Hugoniot residual, or a change of another family's invariant across a fan or a
    contact, above ``CURVE_TOLERANCE`` relative) raise :class:`~partflow.errors.InvalidArgumentError`."""
    k = check_integer("family", family, minimum=0, maximum=system.families - 1)
    wl = check_finite_array("w_left", w_left, shape=(system.families,))
    wr = check_finite_array("w_right", w_right, shape=(system.families,))
    (hl,), (vl,) = system.primitive(wl[:, None])
    (hr,), (vr,) = system.primitive(wr[:, None])
    kind, sigma = system.wave(k, float(hl), float(vl), float(hr), float(vr))
    if kind == "shock":
        off = relative_rankine_hugoniot_residual(system, wl, wr, sigma)
        if off > CURVE_TOLERANCE:
            raise InvalidArgumentError(f"w_left = {wl.tolist()} and w_right = {wr.tolist()} are not joined by a "
                                       f"{k}-shock (relative Rankine-Hugoniot residual {off:.3g})")
        return Wave(k, wl, wr, float(sigma))
    others = [j for j in range(system.families) if j != k]
    off = float(np.max(np.abs(wl[others] - wr[others]) / (1.0 + np.abs(wl[others])), initial=0.0))
    if off > CURVE_TOLERANCE:
        raise InvalidArgumentError(f"w_left = {wl.tolist()} and w_right = {wr.tolist()} are not joined by a "
                                   f"{k}-{kind} (the other invariants change by {off:.3g} relative)")
    return Wave(k, wl, wr, None)


def riemann_waves(system: CharacteristicSystem, w_left: np.ndarray, w_right: np.ndarray) -> list[Wave]:
    """The waves of the Riemann problem ``w_left | w_right``, slowest family first, from the system's
    exact middle states (:meth:`~partflow.systems.characteristic.CharacteristicSystem.riemann_middle`) and wave
    kinds (:func:`make_wave`); families
    across which the state does not change (to 1e-14) give no wave."""
    wl = check_finite_array("w_left", w_left, shape=(system.families,))
    wr = check_finite_array("w_right", w_right, shape=(system.families,))
    (hl,), (vl,) = system.primitive(wl[:, None])
    (hr,), (vr,) = system.primitive(wr[:, None])
    states = [(hl, vl), *system.riemann_middle(float(hl), float(vl), float(hr), float(vr)), (hr, vr)]
    w_states = [system.invariants(np.array([h]), np.array([v]))[:, 0] for h, v in states]
    w_states[0], w_states[-1] = wl, wr  # the outer states exactly as given
    return [make_wave(system, k, w_states[k], w_states[k + 1]) for k in range(system.families)
            if not np.allclose(w_states[k], w_states[k + 1], rtol=0.0, atol=1e-14)]


def boundary_wave(system: CharacteristicSystem, w_inside: np.ndarray, *, at_left: bool, head: float | None = None,
                  velocity: float | None = None) -> tuple[np.ndarray, Wave | None]:
    """Boundary Riemann problem at the left (``at_left``) or right end: the wall state that the
    system's :meth:`~partflow.systems.characteristic.CharacteristicSystem.boundary_state` reaches from
    ``w_inside`` under the imposed ``head`` or ``velocity``, and the wave of the entering family
    (the fastest at the left end, the slowest at the right end) that joins them (``None`` if the
    states agree to 1e-14)."""
    wi = check_finite_array("w_inside", w_inside, shape=(system.families,))
    (h,), (v,) = system.primitive(wi[:, None])
    hb, vb = system.boundary_state(float(h), float(v), at_left=at_left, head=head, velocity=velocity)
    wb = system.invariants(np.array([hb]), np.array([vb]))[:, 0]
    if np.allclose(wb, wi, rtol=0.0, atol=1e-14):
        return wb, None
    family = system.families - 1 if at_left else 0
    return wb, make_wave(system, family, *((wb, wi) if at_left else (wi, wb)))
