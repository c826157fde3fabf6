"""The hyperbolic laws the 1-D methods solve, in a layer of their own so that the CPM
(:mod:`partflow.cpm`) and the finite-volume baselines (:mod:`partflow.fv`) share them without importing
each other: scalar laws in :mod:`partflow.systems.scalar`, systems in characteristic form (Riemann
invariants, speeds, conservation form, Riemann and shock relations) in
:mod:`partflow.systems.characteristic`."""

from partflow.systems.characteristic import (
    CharacteristicSystem,
    IsothermalSystem,
    LinearAcousticSystem,
    WaterHammerSystem,
    rankine_hugoniot_residual,
    relative_rankine_hugoniot_residual,
    satisfies_lax,
    solve_shock,
)
from partflow.systems.scalar import BURGERS, ScalarLaw, linear_advection

__all__ = [
    "BURGERS",
    "CharacteristicSystem",
    "IsothermalSystem",
    "LinearAcousticSystem",
    "ScalarLaw",
    "WaterHammerSystem",
    "linear_advection",
    "rankine_hugoniot_residual",
    "relative_rankine_hugoniot_residual",
    "satisfies_lax",
    "solve_shock",
]
