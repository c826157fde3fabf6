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
from partflow.exact.euler import EulerRiemannSolution, euler_conserved, euler_flux, euler_riemann
from partflow.exact.interactions import ShockInteraction, shock_collision, shock_reflection
from partflow.exact.isothermal import (
    IsothermalRiemannSolution,
    isothermal_boundary_state,
    isothermal_riemann,
    isothermal_shock_from_invariant,
    isothermal_shock_partner,
    isothermal_wave,
)
from partflow.exact.shallow_water import (
    Bore,
    ShallowWaterRiemannSolution,
    bore,
    conjugate_depth_ratio,
    shallow_water_conserved,
    shallow_water_flux,
    shallow_water_riemann,
)
from partflow.exact.simple_wave import isothermal_simple_wave
from partflow.exact.water_hammer import linear_acoustic_riemann, linear_water_hammer

__all__ = [
    "Bore",
    "EulerRiemannSolution",
    "IsothermalRiemannSolution",
    "ShallowWaterRiemannSolution",
    "ShockInteraction",
    "bore",
    "burgers_linear_profile",
    "burgers_merging_shocks",
    "burgers_merging_shocks_positions",
    "burgers_riemann",
    "burgers_sine",
    "burgers_sine_shock_time",
    "conjugate_depth_ratio",
    "euler_conserved",
    "euler_flux",
    "euler_riemann",
    "isothermal_boundary_state",
    "isothermal_riemann",
    "isothermal_shock_from_invariant",
    "isothermal_shock_partner",
    "isothermal_simple_wave",
    "isothermal_wave",
    "linear_acoustic_riemann",
    "linear_water_hammer",
    "shallow_water_conserved",
    "shallow_water_flux",
    "shallow_water_riemann",
    "shock_collision",
    "shock_reflection",
]
