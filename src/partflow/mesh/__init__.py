"""Neutral mesh layer shared by the methods (MPPM and FV import it; it imports no method).

:mod:`cartesian`: the uniform Cartesian staggered mesh with blocked cells (Hwang's slide "Pressure mesh"):
cell and face coordinates, open-face masks, the fill order of blocked cells, the cell net outflow and
the test for a corner block of blocked cells.
:mod:`geometry`: the protocol a channel geometry with blocked cells offers a solver (the backward-facing step).
"""

from partflow.mesh.cartesian import MIN_CELLS, PressureMesh, corner_block
from partflow.mesh.geometry import ChannelGeometry

__all__ = ["MIN_CELLS", "ChannelGeometry", "PressureMesh", "corner_block"]
