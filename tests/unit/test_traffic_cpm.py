"""The LWR map to Burgers, the traffic CPM and FV cases, the traffic study's checks and the CLI."""

from __future__ import annotations

import numpy as np
import pytest

from partflow.cases.cpm_traffic import (
    LAW,
    LIGHT,
    SINE,
    light_clearing,
    run_traffic_case,
    sine_breaking,
    sine_particle_error,
)
from partflow.cli import main
from partflow.errors import InvalidArgumentError
from partflow.systems.traffic import GreenshieldsLaw
from partflow.verification.framework import Kind
from partflow.verification.studies import cpm_traffic


def test_rankine_hugoniot_speed_is_the_burgers_speed_of_the_mapped_states():
    law = GreenshieldsLaw(u_max=2.5, rho_max=0.2)
    for left, right in [(0.0, 0.2), (0.05, 0.15), (0.19, 0.01)]:
        f = law.flux(np.array([left, right]))
        w = law.characteristic_speed(np.array([left, right]))
        assert (f[0] - f[1]) / (left - right) == pytest.approx(0.5 * (w[0] + w[1]), abs=1e-14)
        assert law.shock_speed(left, right) == pytest.approx(0.5 * (w[0] + w[1]), abs=1e-14)
    np.testing.assert_allclose(law.density_from_speed(law.characteristic_speed(np.array([0.0, 0.07]))), [0.0, 0.07])


def test_greenshields_bad_input_names_the_argument():
    with pytest.raises(InvalidArgumentError, match="u_max"):
        GreenshieldsLaw(u_max=-1.0)
    with pytest.raises(InvalidArgumentError, match="rho_max"):
        GreenshieldsLaw(rho_max=0.0)
    with pytest.raises(InvalidArgumentError, match="inflow_left = 1.5"):
        LAW.check_density("inflow_left", 1.5)


def test_godunov_flux_demand_and_supply():
    rho = np.array([0.0, 0.2, 0.5, 0.8, 1.0])
    for left in rho:
        for right in rho:  # Godunov for a concave flux: min over [rho_L, rho_R] or max over [rho_R, rho_L]
            span = np.linspace(min(left, right), max(left, right), 2001)
            expected = LAW.flux(span).min() if left <= right else LAW.flux(span).max()
            assert LAW.godunov_flux(np.array([left]), np.array([right]))[0] == pytest.approx(expected, abs=1e-7)


def test_cpm_sine_exact_at_the_particles_before_breaking_and_breaks_within_a_step():
    t_b, x_b = SINE.breaking()
    assert sine_particle_error(65, [0.5 * t_b, 0.99 * t_b]) < 1e-12
    found = sine_breaking(65)
    assert 0.0 <= found["t_b"] - t_b <= found["dt_max"]
    assert abs(found["x_b"] - x_b) < found["h"]


def test_cpm_red_light_is_exact_and_counts_vehicles():
    r = run_traffic_case("red", "cpm", 33)
    assert r.l1 < 1e-12
    assert r.shock_positions[0] == pytest.approx(-0.6, abs=1e-12)
    assert r.extra["vehicles_end"] - r.extra["vehicles_start"] == pytest.approx(2.0 * 0.21, abs=1e-12)


def test_cpm_light_clearing_time_and_fv_baselines():
    found = light_clearing(65)
    assert found["by_tail"] == pytest.approx(LIGHT.clearing_time, rel=1e-2)
    assert found["by_count"] == pytest.approx(LIGHT.clearing_time, rel=1e-2)
    for method in ("upwind", "vanleer"):
        assert run_traffic_case("light", method, 200).l1 < 0.05


def test_bad_density_in_a_traffic_run_is_refused():
    from partflow.cpm.traffic import TrafficCPM

    with pytest.raises(InvalidArgumentError, match="initial density"):
        TrafficCPM(LAW, lambda x: 2.0 * np.ones_like(x), x_left=0.0, x_right=1.0, count=8)
    with pytest.raises(InvalidArgumentError, match="inflow_right"):
        TrafficCPM(LAW, lambda x: 0.5 * np.ones_like(x), x_left=0.0, x_right=1.0, count=8, inflow_right=-0.1)


def test_a_wrong_shock_speed_fails_the_shock_order_target(monkeypatch):
    sizes = [257, 513, 1025]
    assert cpm_traffic.shock_convergence(sizes)[0][0].passed
    from partflow.cpm.traffic import TrafficCPM

    # a shock particle running 1 % of u_max too fast: the position errors stop converging
    right = TrafficCPM.shocks
    monkeypatch.setattr(TrafficCPM, "shocks", lambda self: [(x + 0.01 * self.time, a, b) for x, a, b in right(self)])
    check = cpm_traffic.shock_convergence(sizes)[0][0]
    assert check.kind is Kind.TARGET and not check.passed


def test_a_wrong_clearing_time_fails_its_target(monkeypatch):
    from partflow.exact import traffic

    monkeypatch.setattr(traffic.QueueRelease, "clearing_time", property(lambda self: 4.2 * self.queue_length))
    checks = cpm_traffic.light_checks([33])[0]
    assert not checks[0].passed and not checks[1].passed


def test_cli_traffic_writes_npz_and_refuses_bad_input(tmp_path, capsys):
    assert main(["run", "traffic", "--case", "red", "--size", "17", "--method", "cpm", "--out", str(tmp_path)]) == 0
    data = np.load(tmp_path / "traffic_red.npz")
    assert str(data["version"]) and float(data["t_end"]) == 2.0 and data["cpm_l1"] < 1e-12
    assert main(["run", "traffic", "--size", "3", "--out", str(tmp_path)]) == 2
    assert main(["run", "traffic", "--t-end", "0", "--out", str(tmp_path)]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert errors[-2].startswith("partflow: error: --size") and errors[-1].startswith("partflow: error: --t-end")


def test_merging_unequal_values_before_breaking_breaks_the_exactness_target():
    t_b, _ = SINE.breaking()
    assert sine_particle_error(1025, [0.9 * t_b], merge_jump=None) > 1e-8  # the default 1 % merge criterion


def test_mapping_check_and_the_kink_order_bands():
    from partflow.verification.studies.cpm_common import fv_order_checks

    assert cpm_traffic.mapping_check().passed
    checks = fv_order_checks("s", "c", {"upwind": 1.0, "vanleer": 4.0 / 3.0}, "kink")
    assert [(round(c.low, 3), round(c.high, 3)) for c in checks] == [(0.8, 1.2), (1.067, 1.6)]
    assert all(c.passed for c in checks)
    assert not fv_order_checks("s", "c", {"upwind": 1.0, "vanleer": 2.0}, "kink")[1].passed
