"""LWR junctions: the node's Riemann solver against a brute-force maximisation, its bad input, the boundary
densities' waves, and the CPM junction runs' flux and vehicle balances (and that they can fail)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from partflow.cases import cpm_traffic_junctions as traffic_junction_cases
from partflow.cases.cpm_traffic_junctions import JUNCTION_CASES, run_junction
from partflow.errors import InvalidArgumentError
from partflow.systems.traffic import GreenshieldsLaw
from partflow.systems.traffic_junctions import boundary_density, diverge_fluxes, merge_fluxes

LAW = GreenshieldsLaw()
RHO = (0.0, 0.2, 0.5, 0.75, 1.0)


def _f(rho):
    return rho * (1.0 - rho)  # Greenshields with u_max = rho_max = 1, written out


def _demand(rho):
    return _f(min(rho, 0.5))


def _supply(rho):
    return _f(max(rho, 0.5))


@pytest.mark.parametrize("rho", list(itertools.product(RHO, repeat=3)))
def test_diverge_is_the_largest_feasible_flow(rho):
    gamma = diverge_fluxes(LAW, *rho, split=(0.3, 0.7))
    grid = np.linspace(0.0, 0.25, 25_001)  # Gamma_1 candidates: a_2 G <= S_2, a_3 G <= S_3, G <= D_1
    feasible = grid[(grid <= _demand(rho[0])) & (0.3 * grid <= _supply(rho[1])) & (0.7 * grid <= _supply(rho[2]))]
    assert gamma[0] == pytest.approx(feasible.max(), abs=1e-5)
    assert gamma[1] + gamma[2] == pytest.approx(gamma[0], abs=1e-15)


@pytest.mark.parametrize("rho", list(itertools.product(RHO, repeat=3)))
def test_merge_maximises_the_outflow_and_follows_the_priority(rho):
    g1, g2, g3 = merge_fluxes(LAW, *rho, priority=0.25)
    d1, d2, s3 = _demand(rho[0]), _demand(rho[1]), _supply(rho[2])
    assert g3 == pytest.approx(min(d1 + d2, s3), abs=1e-15) and g1 + g2 == pytest.approx(g3, abs=1e-15)
    assert -1e-15 <= g1 <= d1 + 1e-15 and -1e-15 <= g2 <= d2 + 1e-15
    if d1 + d2 > s3:  # on the supply line, the feasible point nearest to g1 = p g3
        line = np.linspace(max(0.0, s3 - d2), min(d1, s3), 10_001)
        assert g1 == pytest.approx(line[np.argmin(np.abs(line - 0.25 * s3))], abs=1e-4)


@pytest.mark.parametrize("rho", RHO)
@pytest.mark.parametrize("incoming", [True, False])
def test_boundary_density_carries_the_flux_and_sends_waves_into_the_road(rho, incoming):
    top = _demand(rho) if incoming else _supply(rho)
    for gamma in np.linspace(0.0, top, 7):
        star = boundary_density(LAW, rho, gamma, incoming)
        assert _f(star) == pytest.approx(gamma, abs=1e-12)
        if abs(star - rho) > 1e-12:
            w_road, w_node = 1.0 - 2.0 * rho, 1.0 - 2.0 * star
            if (star > rho) == incoming:  # a shock: its speed points into the road
                speed = (_f(rho) - gamma) / (rho - star)
            else:  # a fan: its edge nearest the node moves at w(rho*)
                speed = w_node
            assert (speed <= 1e-12) if incoming else (speed >= -1e-12), (w_road, w_node, speed)


def test_junction_bad_input_names_the_argument():
    with pytest.raises(InvalidArgumentError, match="sums to"):
        diverge_fluxes(LAW, 0.2, 0.3, 0.4, split=(0.6, 0.5))
    with pytest.raises(InvalidArgumentError, match="rho_2 = 1.2"):
        diverge_fluxes(LAW, 0.2, 1.2, 0.4, split=(0.5, 0.5))
    with pytest.raises(InvalidArgumentError, match="priority"):
        merge_fluxes(LAW, 0.2, 0.3, 0.4, priority=1.5)
    with pytest.raises(InvalidArgumentError, match="rho_3 = -0.1"):
        merge_fluxes(LAW, 0.2, 0.3, -0.1, priority=0.5)


@pytest.mark.parametrize("name", list(JUNCTION_CASES))
def test_cpm_junction_fluxes_and_vehicles_to_round_off(name):
    result = run_junction(name, 33)
    np.testing.assert_allclose(result["gamma_cpm"], result["gamma"], atol=1e-12)
    assert abs(result["total"][0]) < 1e-12


def test_a_node_that_loses_vehicles_fails_the_balance(monkeypatch):
    monkeypatch.setattr(traffic_junction_cases.JunctionCase, "fluxes", lambda self: (0.15, 0.09, 0.05))  # 0.01 lost
    assert abs(run_junction("diverge", 33)["total"][0]) > 1e-3


def test_cli_junction_case(tmp_path, capsys):
    from partflow.cli import main

    assert main(["run", "traffic", "--case", "diverge", "--size", "17", "--out", str(tmp_path)]) == 0
    data = np.load(tmp_path / "traffic_diverge.npz")
    np.testing.assert_allclose(data["gamma_cpm"], data["gamma"], atol=1e-12)
    assert main(["run", "traffic", "--case", "merge", "--t-end", "1", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("partflow: error: --t-end = 1")
