"""LWR junctions run by CPM (issue 19 item 3): a 1-in-2-out diverge with a split ratio and a 2-in-1-out merge,
each road a :class:`~partflow.cpm.traffic.TrafficCPM` and the node the Riemann solver of
:mod:`partflow.systems.traffic_junctions` (Coclite, Garavello & Piccoli 2005).

From constant densities on every road the node's solution is self-similar: each road sees the constant
boundary density ``rho*`` of its node flux for all ``t > 0`` (until a wave returns from the far end), so each
road is the Riemann problem ``rho | rho*`` (incoming, node at ``x = 0`` on ``[-1, 0]``) or ``rho* | rho``
(outgoing, on ``[0, 1]``), whose waves all enter the road. CPM runs it on the road extended by ``0.5`` past the
node with ``rho*`` there (entering at the extension's end where its characteristic points inwards) and the
road's own density entering at the far end; ``t_end = 0.5``, so no wave reaches a far end (speeds at most
``u_max = 1``). CPM's flux through the node is read from its own vehicle count on the road,
``Gamma = f(rho_far) -/+ (N(t) - N(0))/t``, so it tests the waves CPM made, not the state put in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.cpm.traffic import TrafficCPM
from partflow.systems.traffic import GreenshieldsLaw
from partflow.systems.traffic_junctions import boundary_density, diverge_fluxes, merge_fluxes
from partflow.validation import check_choice, check_integer

LAW = GreenshieldsLaw(u_max=1.0, rho_max=1.0)
T_END = 0.5
EXTENSION = 0.5


@dataclass(frozen=True)
class JunctionCase:
    """Densities of the incoming and outgoing roads, and the node's rule (split ratios or priority)."""

    name: str
    incoming: tuple[float, ...]
    outgoing: tuple[float, ...]
    rule: tuple[float, ...]
    description: str

    def fluxes(self) -> tuple[float, ...]:
        """The node's closed-form fluxes, incoming roads first."""
        if len(self.incoming) == 1:
            return diverge_fluxes(LAW, self.incoming[0], *self.outgoing, split=self.rule)
        return merge_fluxes(LAW, *self.incoming, self.outgoing[0], priority=self.rule[0])


JUNCTION_CASES = {
    "diverge": JunctionCase("diverge", (0.4,), (0.9, 0.2), (0.6, 0.4),
                            "1-in-2-out, rho = 0.4 in, 0.9 and 0.2 out, split (0.6, 0.4): road 2's supply limits "
                            "the node (Gamma_1 = S_2/0.6 = 0.15), a queue backs up road 1"),
    "merge": JunctionCase("merge", (0.3, 0.6), (0.2,), (0.5,),
                          "2-in-1-out, rho = 0.3 and 0.6 in, 0.2 out, priority 1/2: the outgoing road's capacity "
                          "0.25 is shared 0.125 + 0.125, queues back up both incoming roads"),
}


def _road(rho: float, rho_node: float, incoming: bool, size: int) -> TrafficCPM:
    if incoming:
        return TrafficCPM(LAW, lambda x: np.where(x < 0.0, rho, rho_node), x_left=-1.0, x_right=EXTENSION,
                          count=size, jumps=(0.0,) if rho != rho_node else (), inflow_left=rho,
                          inflow_right=rho_node, merge_jump=0.0)
    return TrafficCPM(LAW, lambda x: np.where(x < 0.0, rho_node, rho), x_left=-EXTENSION, x_right=1.0, count=size,
                      jumps=(0.0,) if rho != rho_node else (), inflow_left=rho_node, inflow_right=rho,
                      merge_jump=0.0)


def run_junction(name: str, size: int) -> dict[str, np.ndarray]:
    """Run junction case ``name`` with ``size`` particles per road (extension included) to ``T_END``.

    Returns per road (incoming first): the closed-form node flux ``gamma``, CPM's node flux from its vehicle
    count ``gamma_cpm``, the vehicle change ``change`` and the boundary density ``rho_node``; and ``total``,
    ``sum_roads (N(t) - N(0)) - t (sum_in f(rho) - sum_out f(rho))`` (zero when the node conserves vehicles)."""
    case = JUNCTION_CASES[check_choice("case", name, tuple(JUNCTION_CASES))]
    size = check_integer("size", size, minimum=4)
    fluxes = case.fluxes()
    roads = [(rho, True) for rho in case.incoming] + [(rho, False) for rho in case.outgoing]
    gamma_cpm, changes, nodes = [], [], []
    outer = 0.0
    for (rho, incoming), gamma in zip(roads, fluxes, strict=True):
        rho_node = boundary_density(LAW, rho, gamma, incoming)
        solver = _road(rho, rho_node, incoming, size)
        span = (-1.0, 0.0) if incoming else (0.0, 1.0)
        start = solver.vehicles(*span)
        solver.advance(T_END)
        change = solver.vehicles(*span) - start
        far = float(LAW.flux(np.array([rho]))[0])
        gamma_cpm.append(far - change / T_END if incoming else far + change / T_END)
        outer += far if incoming else -far
        changes.append(change)
        nodes.append(rho_node)
    return {"gamma": np.array(fluxes), "gamma_cpm": np.array(gamma_cpm), "change": np.array(changes),
            "rho_node": np.array(nodes), "total": np.array([sum(changes) - T_END * outer])}
