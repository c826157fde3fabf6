"""The exact simple wave of the isothermal system (before breaking) and the CPM on it."""

import numpy as np
import pytest

from partflow.cases.cpm_smooth import HUMP, hump_breaking, run_hump
from partflow.errors import InvalidArgumentError
from partflow.exact.simple_wave import hump, isothermal_simple_wave


def test_simple_wave_is_constant_along_its_characteristics():
    t = 0.9 * hump_breaking()
    feet = np.linspace(0.0, 0.6, 61)
    w = hump(feet, **HUMP)
    x = feet + (w + 1.0) * t  # w- = 0: speed v + 1 = w+ + 1
    h, v = isothermal_simple_wave(x, t, **HUMP)
    assert np.max(np.abs(h - w)) < 1e-13 and np.max(np.abs(v - w)) < 1e-13


def test_simple_wave_refuses_times_after_breaking():
    with pytest.raises(InvalidArgumentError, match="breaking time"):
        isothermal_simple_wave(np.array([0.5]), 1.01 * hump_breaking(), **HUMP)


def test_cpm_on_the_hump_converges_at_second_order_before_breaking():
    errors = [run_hump("cpm", n, t_end=0.7 * hump_breaking()).l1 for n in (21, 41)]
    assert 3.0 < errors[0] / errors[1] < 5.0
