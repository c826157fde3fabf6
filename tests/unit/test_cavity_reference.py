"""The cavity reference study's pieces: Richardson/GCI per point, bands, the cache, the MPPM checks."""

import numpy as np
import pandas as pd
import pytest

from partflow.verification.framework import Kind
from partflow.verification.studies.cavity import mppm_checks
from partflow.verification.studies.cavity_common import CavityPlan
from partflow.verification.studies.cavity_reference import (
    UNPROVEN_SAFETY,
    Reference,
    excess_over_band,
    extrapolate,
    own_error,
    steady_solution,
)


def ladder_values(order: float, meshes=(16, 32, 64)) -> dict[int, np.ndarray]:
    exact = np.array([0.3, -0.2, 0.05])
    return {n: exact + np.array([1.0, -2.0, 0.5]) * (1.0 / n) ** order for n in meshes}


def test_second_order_data_extrapolate_exactly_with_celik_band():
    reference = extrapolate((16, 32, 64), ladder_values(2.0))
    assert reference.value == pytest.approx([0.3, -0.2, 0.05], abs=1e-12)
    assert reference.order == pytest.approx(2.0, abs=1e-9)
    assert np.all(reference.safety == 1.25)
    fine_error = np.abs(ladder_values(2.0)[64] - np.array([0.3, -0.2, 0.05]))
    assert reference.band == pytest.approx((1.25 + 1.0) * fine_error, rel=1e-9)  # GCI around phi_1, moved to phi_ext


def test_first_order_data_get_the_unproven_safety_factor_and_cover_the_exact_value():
    values = ladder_values(1.0)
    reference = extrapolate((16, 32, 64), values)
    assert np.all(reference.safety == UNPROVEN_SAFETY)
    assert reference.order == pytest.approx(1.0, abs=1e-9)
    assert np.all(np.abs(reference.value - np.array([0.3, -0.2, 0.05])) <= reference.band)


def test_excess_over_band_and_own_error():
    reference = Reference(np.array([1.0, 2.0]), np.array([0.1, 0.0]), np.array([2.0, 2.0]), np.ones(2),
                          {8: np.array([1.5, 2.0])})
    assert excess_over_band(np.array([1.05, 2.0]), reference) == pytest.approx(0.0)
    assert excess_over_band(np.array([1.3, 2.0]), reference) == pytest.approx(0.2)
    assert own_error(reference, 8) == pytest.approx(0.5)


def test_steady_solution_is_kept_on_disk(tmp_path):
    first = steady_solution(str(tmp_path), 8, 100)
    assert list(tmp_path.glob("steady_re100_n8_*.npz"))
    steady_solution.cache_clear()
    again = steady_solution(str(tmp_path), 8, 100)
    assert np.array_equal(first.psi, again.psi) and again.newton_steps == first.newton_steps


def errors_for(ps: float, sd: float, meshes=(32,)) -> dict[str, dict[int, dict]]:
    return {m: {n: {"max|f-ref|": value * 32 / n, "outside ref band": value * 32 / n - 1e-3} for n in meshes}
            for m, value in (("ps", ps), ("sd", sd))}


QUICK = CavityPlan((100,), (32,), (32,), (20.0,), False)


def test_mppm_checks_tell_sd_from_ps():
    passed = {c.name: c for c in mppm_checks(100, QUICK, errors_for(0.04, 0.01), 1e-3)}
    failed = {c.name: c for c in mppm_checks(100, QUICK, errors_for(0.01, 0.04), 1e-3)}
    ratio = "Re 100, 32^2: PS/SD max|f - ref|"
    assert passed[ratio].passed and not failed[ratio].passed
    assert all(c.kind is Kind.CHECK for c in passed.values())
    same = {c.name: c for c in mppm_checks(100, QUICK, errors_for(0.02, 0.02), 1e-3)}
    assert not same[ratio].passed                     # PS where SD is asked: equal errors must fail


def test_mppm_sd_at_the_target_mesh_is_a_target_and_orders_are_judged():
    plan = CavityPlan((400,), (32, 64, 128), (32, 64, 128), (60.0,), True)
    checks = {c.name: c for c in mppm_checks(400, plan, errors_for(0.08, 0.02, (32, 64, 128)), 1e-3)}
    assert checks["Re 400: SD max(|f - ref| - GCI band) at 128^2"].kind is Kind.TARGET
    sd_order = checks["Re 400: SD: observed order of max|f - ref| over 32^2, 64^2, 128^2"]
    assert sd_order.kind is Kind.CHECK and sd_order.observed == pytest.approx(1.0)
    assert checks["Re 400: PS: observed order of max|f - ref| over 32^2, 64^2, 128^2"].kind is Kind.OBSERVATION


def test_ps_is_judged_only_on_the_meshes_it_runs():
    plan = CavityPlan((1000,), (32, 64, 128), (32, 64), (100.0,), True)
    errors = errors_for(0.08, 0.02, (32, 64, 128))
    del errors["ps"][128]
    checks = {c.name: c for c in mppm_checks(1000, plan, errors, 1e-3)}
    assert {"Re 1000, 32^2: PS/SD max|f - ref|", "Re 1000, 64^2: PS/SD max|f - ref|"} <= set(checks)
    assert "Re 1000, 128^2: PS/SD max|f - ref|" not in checks
    assert "Re 1000: PS: observed order of max|f - ref| over 32^2, 64^2" in checks


def test_density_checks_fail_when_ps_beats_sd():
    from partflow.verification.studies.cavity_cloud import density_checks

    frame = pd.DataFrame({"method": ["PS", "SD", "PS", "SD"], "particles per cell": [1, 1, 4, 4],
                          "max|f-ref|": [0.04, 0.02, 0.01, 0.02]})
    checks, verdicts = density_checks(frame, 1e-3)
    judged = [c for c in checks if c.kind is Kind.CHECK]
    assert [c.passed for c in judged] == [True, False]
    assert len(checks) == 4 and "decreases" in verdicts[0]
