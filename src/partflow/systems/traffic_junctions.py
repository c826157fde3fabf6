"""Junctions of LWR roads (Greenshields flux, :mod:`partflow.systems.traffic`): the Riemann solver at a node
after Coclite, Garavello & Piccoli (2005), "Traffic flow on a road network", SIAM J. Math. Anal. 36(6).

Each incoming road offers its *demand* ``D(rho) = f(min(rho, rho_c))`` and each outgoing road its *supply*
``S(rho) = f(max(rho, rho_c))`` (``rho_c = rho_max/2``); the node's fluxes maximise the flow through it subject
to them and to the turning rule:

* 1-in-2-out (diverge) with split ratios ``(a_2, a_3)``, ``a_2 + a_3 = 1``: ``Gamma_1 = min(D_1, S_2/a_2, S_3/a_3)``,
  ``Gamma_2 = a_2 Gamma_1``, ``Gamma_3 = a_3 Gamma_1``;
* 2-in-1-out (merge) with priority ``p`` of road 1: ``Gamma_3 = min(D_1 + D_2, S_3)``; where the supply is short
  the point of ``Gamma_1 + Gamma_2 = S_3`` inside ``[0, D_1] x [0, D_2]`` closest to the priority line
  ``Gamma_1 = p Gamma_3``: ``Gamma_1 = median(S_3 - D_2, p S_3, D_1)``, ``Gamma_2 = S_3 - Gamma_1``.

Vehicles are conserved at the node (``sum Gamma_in = sum Gamma_out``). Each road then sees a boundary density
``rho*`` with ``f(rho*) = Gamma`` whose Riemann problem with the road's own density sends waves only into the
road: on an incoming road ``rho* = rho`` where the demand is met by free flow (``rho <= rho_c``), otherwise the
congested root ``rho_max (1 + sqrt(1 - Gamma/f_c))/2``; on an outgoing road ``rho* = rho`` where the supply is
met by a congested road (``rho >= rho_c``), otherwise the free root ``rho_max (1 - sqrt(1 - Gamma/f_c))/2``
(``f_c = u_max rho_max/4``, the capacity).
"""

from __future__ import annotations

import math

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.systems.traffic import GreenshieldsLaw
from partflow.validation import check_real


def demand(law: GreenshieldsLaw, rho: float) -> float:
    """``D(rho) = f(min(rho, rho_c))``."""
    return float(law.flux(np.array([min(rho, law.critical_density)]))[0])


def supply(law: GreenshieldsLaw, rho: float) -> float:
    """``S(rho) = f(max(rho, rho_c))``."""
    return float(law.flux(np.array([max(rho, law.critical_density)]))[0])


def _densities(law: GreenshieldsLaw, **roads: float) -> list[float]:
    return [float(law.check_density(name, check_real(name, rho))[0]) for name, rho in roads.items()]


def diverge_fluxes(law: GreenshieldsLaw, rho_1: float, rho_2: float, rho_3: float,
                   split: tuple[float, float]) -> tuple[float, float, float]:
    """``(Gamma_1, Gamma_2, Gamma_3)`` of a 1-in-2-out node: road 1 in, roads 2 and 3 out, ``split = (a_2, a_3)``."""
    r1, r2, r3 = _densities(law, rho_1=rho_1, rho_2=rho_2, rho_3=rho_3)
    if len(split) != 2:
        raise InvalidArgumentError(f"split = {split!r} must give the two outgoing roads' ratios")
    a2, a3 = (check_real(f"split[{k}]", a, low=0.0, high=1.0, low_open=True) for k, a in enumerate(split))
    if abs(a2 + a3 - 1.0) > 1e-12:
        raise InvalidArgumentError(f"split = ({a2:g}, {a3:g}) sums to {a2 + a3:.15g}, not 1")
    gamma = min(demand(law, r1), supply(law, r2) / a2, supply(law, r3) / a3)
    return gamma, a2 * gamma, a3 * gamma


def merge_fluxes(law: GreenshieldsLaw, rho_1: float, rho_2: float, rho_3: float,
                 priority: float) -> tuple[float, float, float]:
    """``(Gamma_1, Gamma_2, Gamma_3)`` of a 2-in-1-out node: roads 1 and 2 in, road 3 out, ``priority`` of road 1."""
    r1, r2, r3 = _densities(law, rho_1=rho_1, rho_2=rho_2, rho_3=rho_3)
    p = check_real("priority", priority, low=0.0, high=1.0)
    d1, d2, s3 = demand(law, r1), demand(law, r2), supply(law, r3)
    if d1 + d2 <= s3:
        return d1, d2, d1 + d2
    g1 = float(np.median([s3 - d2, p * s3, d1]))
    return g1, s3 - g1, s3


def boundary_density(law: GreenshieldsLaw, rho: float, flux: float, incoming: bool) -> float:
    """The density ``rho*`` at the node end of a road of density ``rho`` that carries ``flux`` (module docstring)."""
    capacity = 0.25 * law.u_max * law.rho_max
    gamma = check_real("flux", flux, low=0.0, high=capacity * (1.0 + 1e-14))
    root = math.sqrt(max(0.0, 1.0 - gamma / capacity))
    rho_c = law.critical_density
    met = abs(float(law.flux(np.array([rho]))[0]) - gamma) <= 1e-14 * capacity
    if incoming:
        return rho if (met and rho <= rho_c) else 0.5 * law.rho_max * (1.0 + root)
    return rho if (met and rho >= rho_c) else 0.5 * law.rho_max * (1.0 - root)
