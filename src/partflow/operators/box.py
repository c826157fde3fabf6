"""The computational box: an axis-aligned domain, each direction bounded or periodic."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from partflow.errors import InvalidArgumentError
from partflow.validation import check_finite_array, check_integer, check_real


@dataclass(frozen=True)
class Box:
    """Axis-aligned box ``lower <= x < upper``; ``periodic[k]`` wraps direction ``k``.

    In a periodic direction distances use the minimum image, so the influence radius must be
    below half the period (checked by the operators).
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    periodic: tuple[bool, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.periodic, tuple | list) or not all(
                isinstance(v, bool | np.bool_) for v in self.periodic):
            raise InvalidArgumentError(
                f"box.periodic = {self.periodic!r} must be a tuple of booleans, one per direction")
        lower = check_finite_array("box.lower", self.lower, ndim=1)
        upper = check_finite_array("box.upper", self.upper, ndim=1, shape=(lower.size,))
        if lower.size not in (1, 2):
            raise InvalidArgumentError(f"box dimension = {lower.size} is outside the allowed range [1, 2]")
        if len(self.periodic) != lower.size:
            raise InvalidArgumentError(
                f"box.periodic has {len(self.periodic)} entries, expected {lower.size} (one per direction)")
        if np.any(upper <= lower):
            raise InvalidArgumentError(f"box.upper = {tuple(upper)} must exceed box.lower = {tuple(lower)}")
        object.__setattr__(self, "lower", tuple(float(v) for v in lower))
        object.__setattr__(self, "upper", tuple(float(v) for v in upper))
        object.__setattr__(self, "periodic", tuple(bool(v) for v in self.periodic))

    @property
    def dimension(self) -> int:
        return len(self.lower)

    @property
    def lengths(self) -> np.ndarray:
        return np.asarray(self.upper) - np.asarray(self.lower)

    @classmethod
    def unit(cls, dimension: int, periodic: bool = True) -> Box:
        """The unit interval or unit square, periodic in every direction or in none."""
        d = check_integer("dimension", dimension, minimum=1, maximum=2)
        if not isinstance(periodic, bool | np.bool_):
            raise InvalidArgumentError(f"periodic must be True or False, got {periodic!r}")
        return cls((0.0,) * d, (1.0,) * d, (bool(periodic),) * d)

    @classmethod
    def enclosing(cls, positions: np.ndarray, margin: float) -> Box:
        """A non-periodic box around ``positions`` (shape ``(n, d)``) with ``margin`` on every side."""
        pts = check_finite_array("positions", positions, ndim=2)
        margin = check_real("margin", margin, low=0.0, low_open=True)
        return cls(tuple(pts.min(axis=0) - margin), tuple(pts.max(axis=0) + margin), (False,) * pts.shape[1])
