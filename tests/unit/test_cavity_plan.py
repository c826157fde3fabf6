"""The MPPM cavity plan every cavity study reads, and the steady-state measure that guards its trimmed end times."""

from pathlib import Path

import numpy as np
import pytest

from partflow.verification.framework import StudyContext
from partflow.verification.studies.cavity import STEADY_DRIFT, _steady_check
from partflow.verification.studies.cavity_common import FULL_END_TIMES, PS_FULL_LARGEST, mppm_plan, steady_drift


def test_quick_plan_runs_both_methods_on_one_mesh(monkeypatch):
    monkeypatch.delenv("PARTFLOW_CAVITY_MESHES", raising=False)
    plan = mppm_plan(StudyContext(out_dir=Path("."), full=False))
    assert plan.reynolds == (100,) and plan.meshes == plan.ps_meshes == (32,)
    assert plan.methods(32) == ("ps", "sd") and plan.compared == 32 and plan.t_end(100) == 20.0


def test_full_plan_runs_sd_everywhere_and_ps_up_to_its_limit(monkeypatch):
    monkeypatch.delenv("PARTFLOW_CAVITY_MESHES", raising=False)
    plan = mppm_plan(StudyContext(out_dir=Path("."), full=True))
    assert plan.meshes == (32, 64, 128) and all(n <= PS_FULL_LARGEST for n in plan.ps_meshes)
    assert plan.methods(128) == ("sd",) and plan.methods(64) == ("ps", "sd")
    assert [plan.t_end(re) for re in plan.reynolds] == [FULL_END_TIMES[re] for re in plan.reynolds]
    assert plan.t_end(1000) == 100.0  # the seed's end time where the flow settles last
    assert "trimmed" in plan.describe()


def _history(flow):
    time = np.linspace(0.0, 40.0, flow.size)
    out = np.zeros((flow.size, 4))
    out[:, 0], out[:, 3] = time, flow
    return out


def test_steady_drift_sees_a_trend_and_ignores_noise():
    rng = np.random.default_rng(1)
    time = np.linspace(0.0, 40.0, 4001)
    noisy = 0.1 * (1.0 + 0.005 * rng.standard_normal(time.size))
    assert steady_drift(_history(noisy)) < 1e-3
    growing = 0.1 * (1.0 + 0.002 * time)  # 2 % per 10 time units
    assert steady_drift(_history(growing)) == pytest.approx(0.02 / 1.07, rel=0.02)


class _Run:
    def __init__(self, history):
        self._history = history

    def history_array(self):
        return self._history


def test_steady_check_fails_a_run_still_settling_at_full_size():
    time = np.linspace(0.0, 40.0, 4001)
    settling = _Run(_history(0.1 * (1.0 - np.exp(-time / 15.0))))
    check = _steady_check("SD Re 1000 128^2", settling, full=True)
    assert check.observed > STEADY_DRIFT and not check.passed
    quick = _steady_check("SD Re 100 32^2", settling, full=False)
    assert quick.kind.name == "OBSERVATION"
