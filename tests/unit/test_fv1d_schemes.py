"""UD and Van Leer finite-volume schemes: conservation, orders, bad input."""

import math

import numpy as np
import pytest

from partflow.errors import InvalidArgumentError
from partflow.fv import ScalarFVLaw, SystemFVLaw, solve_fv
from partflow.systems.characteristic import IsothermalSystem
from partflow.systems.scalar import BURGERS, linear_advection


def _advect(scheme, cells):
    law = ScalarFVLaw(linear_advection(1.0))
    r = solve_fv(law, lambda x: np.sin(2 * math.pi * x)[None], x_left=0, x_right=1, cells=cells, t_end=1.0,
                 scheme=scheme, periodic=True, cfl=0.5)
    return np.mean(np.abs(r.primitive[0] - np.sin(2 * math.pi * r.centres)))


@pytest.mark.parametrize("scheme,order", [("upwind", 1.0), ("vanleer", 2.0)])
def test_smooth_advection_orders(scheme, order):
    e1, e2 = _advect(scheme, 64), _advect(scheme, 128)
    assert abs(math.log2(e1 / e2) - order) < 0.35


def test_periodic_burgers_conserves_mass_through_the_shock():
    law = ScalarFVLaw(BURGERS)
    r0 = solve_fv(law, lambda x: (0.3 + np.sin(2 * math.pi * x))[None], x_left=0, x_right=1, cells=100,
                  t_end=0.0, periodic=True)
    r = solve_fv(law, lambda x: (0.3 + np.sin(2 * math.pi * x))[None], x_left=0, x_right=1, cells=100,
                 t_end=0.5, periodic=True)
    assert np.sum(r.primitive) == pytest.approx(np.sum(r0.primitive), rel=1e-13)


def test_isothermal_still_state_stays_still():
    law = SystemFVLaw(IsothermalSystem())
    r = solve_fv(law, lambda x: np.array([1.0 + 0 * x, 0 * x]), x_left=0, x_right=1, cells=20, t_end=0.3)
    assert np.allclose(r.primitive, [[1.0], [0.0]], atol=1e-14)


def test_bad_input_gives_clear_errors():
    law = ScalarFVLaw(BURGERS)
    with pytest.raises(InvalidArgumentError, match="x_left"):
        solve_fv(law, lambda x: x[None], x_left=1, x_right=1, cells=10, t_end=0.1)
    with pytest.raises(InvalidArgumentError, match="cells"):
        solve_fv(law, lambda x: x[None], x_left=0, x_right=1, cells=1, t_end=0.1)
    with pytest.raises(InvalidArgumentError, match="scheme"):
        solve_fv(law, lambda x: x[None], x_left=0, x_right=1, cells=10, t_end=0.1, scheme="weno")
    with pytest.raises(InvalidArgumentError, match="finite"):
        solve_fv(law, lambda x: np.full_like(x, np.nan)[None], x_left=0, x_right=1, cells=10, t_end=0.1)
    with pytest.raises(InvalidArgumentError, match="cfl"):
        solve_fv(law, lambda x: x[None], x_left=0, x_right=1, cells=10, t_end=0.1, cfl=1.5)
