"""What a solver needs from a channel geometry with blocked cells (Hwang's slides "Backward facing step flow").

A structural protocol: :class:`partflow.mppm.step.StepGeometry` satisfies it without importing this
module, so the FV solver can run on the step that MPPM runs on without importing MPPM.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from partflow.mesh.cartesian import PressureMesh


@runtime_checkable
class ChannelGeometry(Protocol):
    """A channel from an inlet at ``x = lower[0]`` to an outlet at ``x = upper[0]`` with blocked cells.

    ``mesh()``: the Cartesian mesh with the solid cells blocked; ``inflow(y)``: the inflow ``u(y)`` on
    the inlet (zero outside it); ``step_height``: the length ``S`` that the separation lengths are
    measured in.
    """

    @property
    def step_height(self) -> float: ...

    def mesh(self) -> PressureMesh: ...

    def inflow(self, y: np.ndarray) -> np.ndarray: ...
