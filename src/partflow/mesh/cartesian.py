"""The Cartesian staggered mesh that MPPM and FV share (Hwang's slide "Pressure mesh").

Plain geometry, no solver: pressure lives at cell centres; the normal velocities ``u_e`` and ``v_n``
live on the cell faces (a staggered MAC layout). ``blocked`` marks solid cells (the backward-facing step needs them):
a face is *open* when both cells beside it are fluid; every other face, and every face on the
outer box, carries the wall's velocity and no pressure correction. Each method brings its own
pressure solve (:class:`partflow.mppm.pressure.PressureSolver`, :class:`partflow.fv.projection.MACProjection`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.validation import check_finite_array, check_integer

MIN_CELLS = 4


@dataclass(frozen=True)
class PressureMesh:
    """Uniform ``nx`` x ``ny`` cell-centred mesh on ``[lower, upper]``.

    Array conventions: cell arrays have shape ``(nx, ny)`` (index ``[i, j]`` = x, y);
    x-face arrays ``(nx + 1, ny)``; y-face arrays ``(nx, ny + 1)``.
    """

    nx: int
    ny: int
    lower: tuple[float, float] = (0.0, 0.0)
    upper: tuple[float, float] = (1.0, 1.0)
    blocked: np.ndarray | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        check_integer("nx", self.nx, minimum=MIN_CELLS)
        check_integer("ny", self.ny, minimum=MIN_CELLS)
        lo = check_finite_array("lower", self.lower, shape=(2,))
        hi = check_finite_array("upper", self.upper, shape=(2,))
        if np.any(hi <= lo):
            raise InvalidArgumentError(f"upper = {tuple(hi)} must exceed lower = {tuple(lo)} in every direction")
        object.__setattr__(self, "lower", (float(lo[0]), float(lo[1])))
        object.__setattr__(self, "upper", (float(hi[0]), float(hi[1])))
        if self.blocked is not None:
            mask = np.array(self.blocked, dtype=bool)  # a copy, read-only: open_face_points is cached
            mask.flags.writeable = False
            if mask.shape != (self.nx, self.ny):
                raise InvalidArgumentError(f"blocked has shape {mask.shape}, expected ({self.nx}, {self.ny})")
            if mask.all():
                raise InvalidArgumentError("blocked marks every cell solid; at least one fluid cell is needed")
            object.__setattr__(self, "blocked", mask if mask.any() else None)

    @property
    def dx(self) -> float:
        return (self.upper[0] - self.lower[0]) / self.nx

    @property
    def dy(self) -> float:
        return (self.upper[1] - self.lower[1]) / self.ny

    @property
    def fluid(self) -> np.ndarray:
        """``(nx, ny)`` bool: True for fluid cells."""
        if self.blocked is None:
            return np.ones((self.nx, self.ny), dtype=bool)
        return ~self.blocked

    def x_faces(self) -> np.ndarray:
        """x coordinates of the cell edges, ``nx + 1`` values."""
        return np.linspace(self.lower[0], self.upper[0], self.nx + 1)

    def y_faces(self) -> np.ndarray:
        """y coordinates of the cell edges, ``ny + 1`` values."""
        return np.linspace(self.lower[1], self.upper[1], self.ny + 1)

    def x_centres(self) -> np.ndarray:
        return self.lower[0] + (np.arange(self.nx) + 0.5) * self.dx

    def y_centres(self) -> np.ndarray:
        return self.lower[1] + (np.arange(self.ny) + 0.5) * self.dy

    @functools.cached_property
    def open_face_points(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(points, open_x, open_y)``: the centres of the open x-faces (in ``open_x`` order) then of
        the open y-faces, and the two masks; computed once per mesh (read-only arrays)."""
        open_x, open_y = self.open_x_faces(), self.open_y_faces()
        gx, gy = np.meshgrid(self.x_faces(), self.y_centres(), indexing="ij")
        hx, hy = np.meshgrid(self.x_centres(), self.y_faces(), indexing="ij")
        points = np.concatenate([np.c_[gx[open_x], gy[open_x]], np.c_[hx[open_y], hy[open_y]]])
        for array in (points, open_x, open_y):
            array.flags.writeable = False
        return points, open_x, open_y

    @functools.cached_property
    def blocked_fill_order(self) -> tuple[np.ndarray, np.ndarray]:
        """``(targets, sources)``: the blocked cells (flat indices) in the order in which they are filled
        from their neighbours, layer by layer from the fluid inwards, and for each its four neighbours
        (x-1, x+1, y-1, y+1; -1 where that neighbour is outside the box or not yet filled when its
        layer starts). MPPM's :func:`~partflow.mppm.interpolation.ghost_padded_pressure` fills by it; computed once
        per mesh (read-only arrays)."""
        index = np.arange(self.nx * self.ny).reshape(self.nx, self.ny)
        known = self.fluid.copy()
        targets, sources = [np.empty(0, dtype=np.int64)], [np.empty((0, 4), dtype=np.int64)]
        while not known.all():
            layer = []
            for axis in (0, 1):
                for shift in (1, -1):
                    source = np.roll(np.where(known, index, -1), shift, axis=axis)
                    edge = [slice(None)] * 2
                    edge[axis] = 0 if shift == 1 else -1
                    source[tuple(edge)] = -1
                    layer.append(source)
            new = ~known & (np.stack(layer) >= 0).any(axis=0)
            targets.append(index[new])
            sources.append(np.stack([source[new] for source in layer], axis=1))
            known |= new
        order = (np.concatenate(targets), np.concatenate(sources))
        for array in order:
            array.flags.writeable = False
        return order

    def open_x_faces(self) -> np.ndarray:
        """``(nx + 1, ny)`` bool: x-faces with fluid on both sides (outer box faces are closed)."""
        fluid = self.fluid
        mask = np.zeros((self.nx + 1, self.ny), dtype=bool)
        mask[1:-1] = fluid[1:] & fluid[:-1]
        return mask

    def open_y_faces(self) -> np.ndarray:
        """``(nx, ny + 1)`` bool: y-faces with fluid on both sides (outer box faces are closed)."""
        fluid = self.fluid
        mask = np.zeros((self.nx, self.ny + 1), dtype=bool)
        mask[:, 1:-1] = fluid[:, 1:] & fluid[:, :-1]
        return mask

    def cell_of(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cell indices ``(i, j)`` of ``points`` (shape ``(n, 2)``), clipped into the mesh."""
        i = np.floor((points[:, 0] - self.lower[0]) / self.dx).astype(np.int64)
        j = np.floor((points[:, 1] - self.lower[1]) / self.dy).astype(np.int64)
        return np.clip(i, 0, self.nx - 1), np.clip(j, 0, self.ny - 1)

    def divergence(self, u_face: np.ndarray, v_face: np.ndarray) -> np.ndarray:
        """Cell net outflow ``(u_e - u_w) dy + (v_n - v_s) dx`` (Hwang's slide "Pressure mesh")."""
        return (u_face[1:] - u_face[:-1]) * self.dy + (v_face[:, 1:] - v_face[:, :-1]) * self.dx


def corner_block(blocked: np.ndarray | None) -> tuple[int, int] | None:
    """``(nu, ns)`` if ``blocked`` is exactly the lower-left rectangle ``[:nu, :ns]`` of cells with
    fluid beside and above it (``0 < nu < nx``, ``0 < ns < ny``), else None."""
    if blocked is None:
        return None
    nx, ny = blocked.shape
    nu, ns = int(blocked[:, 0].sum()), int(blocked[0, :].sum())
    if not (0 < nu < nx and 0 < ns < ny):
        return None
    rectangle = np.zeros_like(blocked)
    rectangle[:nu, :ns] = True
    return (nu, ns) if np.array_equal(rectangle, blocked) else None
