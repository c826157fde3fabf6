"""The FV baselines' order and accuracy checks in the CPM studies: theory bands, a Van Leer fallen back to
upwind fails, a missing method is an error, not a skipped check."""

import pandas as pd
import pytest

from partflow.verification.studies.cpm_common import fv_order_checks


def _frame(vanleer_factor: float) -> pd.DataFrame:
    rows = []
    for n in (100, 200, 400):
        upwind = 1.0 / n
        rows.append({"method": "upwind", "N (initial)": n, "L1": upwind})
        rows.append({"method": "vanleer", "N (initial)": n, "L1": vanleer_factor * upwind})
    return pd.DataFrame(rows)


def test_jump_orders_in_theory_pass_and_van_leer_must_beat_upwind():
    checks = fv_order_checks("s", "tube", {"upwind": 0.9, "vanleer": 1.0}, "jumps", frame=_frame(0.5))
    assert [c.passed for c in checks] == [True, True, True]
    same = fv_order_checks("s", "tube", {"upwind": 0.9, "vanleer": 0.9}, "jumps", frame=_frame(1.0))
    assert [c.passed for c in same] == [True, True, False]  # Van Leer = upwind: the accuracy check fails


@pytest.mark.parametrize("solution, orders, passed", [
    ("smooth", {"upwind": 1.0, "vanleer": 1.0}, [True, False]),  # first-order Van Leer on smooth data
    ("smooth", {"upwind": 2.0, "vanleer": 2.0}, [False, True]),  # upwind cannot be second order
    ("jumps", {"upwind": 0.2, "vanleer": 1.0}, [False, True]),   # below the monotone rate 1/2
])
def test_orders_outside_theory_fail(solution, orders, passed):
    assert [c.passed for c in fv_order_checks("s", "c", orders, solution)] == passed


def test_a_missing_method_is_an_error():
    with pytest.raises(ValueError, match="vanleer"):
        fv_order_checks("s", "c", {"upwind": 1.0}, "smooth")
