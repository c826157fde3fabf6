"""Exact solutions used to verify the CPM and finite-volume solvers (seed CPM slides)."""

from partflow.exact.burgers import (
    burgers_linear_profile,
    burgers_riemann,
    burgers_sine,
    burgers_sine_shock_time,
)
from partflow.exact.isothermal import IsothermalRiemannSolution, isothermal_riemann
from partflow.exact.water_hammer import linear_water_hammer

__all__ = [
    "IsothermalRiemannSolution",
    "burgers_linear_profile",
    "burgers_riemann",
    "burgers_sine",
    "burgers_sine_shock_time",
    "isothermal_riemann",
    "linear_water_hammer",
]
