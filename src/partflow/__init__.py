"""partflow: reference implementation and verification suite for Yao-Hsin Hwang's particle methods.

* MPPM — moving particles with an embedded pressure mesh (incompressible flow).
* CPM — characteristic particles for 1-D hyperbolic systems.

The verification harness is ``partflow.verification`` and its reference tables ``partflow.reference_data``
(in a checkout, the top-level folders ``verification/`` and ``reference_data/``: :mod:`partflow.source_tree`).
"""

from partflow.errors import (
    DegenerateNeighbourhoodError,
    InvalidArgumentError,
    PartflowError,
    SimulationBlowUpError,
)
from partflow.kernel_cache import discard_stale_kernel_caches, ensure_kernel_cache
from partflow.source_tree import install as _map_checkout_harness

# Before any kernel is decorated: a read-only install falls back to a private cache folder, then to
# no cache (numba would refuse to decorate); numba's cache does not see edits to the kernels a cached
# kernel calls from another file (partflow.kernel_cache).
ensure_kernel_cache()
discard_stale_kernel_caches()
_map_checkout_harness()

__version__ = "0.1.0"

__all__ = [
    "DegenerateNeighbourhoodError",
    "InvalidArgumentError",
    "PartflowError",
    "SimulationBlowUpError",
    "__version__",
]
