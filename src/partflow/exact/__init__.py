"""Exact solutions used to verify the CPM and finite-volume solvers (seed CPM slides); second
implementations built differently, to check these, are in :mod:`partflow.exact.independent`."""

from partflow.exact.burgers import (
    burgers_linear_profile,
    burgers_merging_shocks,
    burgers_merging_shocks_positions,
    burgers_riemann,
    burgers_sine,
    burgers_sine_shock_time,
)
from partflow.exact.interactions import ShockInteraction, shock_collision, shock_reflection
from partflow.exact.isothermal import (
    IsothermalRiemannSolution,
    isothermal_boundary_state,
    isothermal_riemann,
    isothermal_shock_from_invariant,
    isothermal_shock_partner,
    isothermal_wave,
)
from partflow.exact.simple_wave import isothermal_simple_wave
from partflow.exact.water_hammer import linear_acoustic_riemann, linear_water_hammer

__all__ = [
    "IsothermalRiemannSolution",
    "ShockInteraction",
    "burgers_linear_profile",
    "burgers_merging_shocks",
    "burgers_merging_shocks_positions",
    "burgers_riemann",
    "burgers_sine",
    "burgers_sine_shock_time",
    "isothermal_boundary_state",
    "isothermal_riemann",
    "isothermal_shock_from_invariant",
    "isothermal_shock_partner",
    "isothermal_simple_wave",
    "isothermal_wave",
    "linear_acoustic_riemann",
    "linear_water_hammer",
    "shock_collision",
    "shock_reflection",
]
