"""partflow: reference implementation and verification suite for Yao-Hsin Hwang's particle methods.

* MPPM — moving particles with an embedded pressure mesh (incompressible flow).
* CPM — characteristic particles for 1-D hyperbolic systems.
"""

from partflow.errors import (
    DegenerateNeighbourhoodError,
    InvalidArgumentError,
    PartflowError,
    SimulationBlowUpError,
)

__version__ = "0.1.0"

__all__ = [
    "DegenerateNeighbourhoodError",
    "InvalidArgumentError",
    "PartflowError",
    "SimulationBlowUpError",
    "__version__",
]
