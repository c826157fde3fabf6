"""Error classes of partflow.

Every public entry point validates its arguments and raises one of these, with a message that
names the argument, the value it got and the allowed range. All are ``ValueError`` subclasses
of :class:`PartflowError`, so callers can catch them generically.
"""

from __future__ import annotations


class PartflowError(ValueError):
    """Base class of every error that partflow raises on purpose."""


class InvalidArgumentError(PartflowError):
    """An argument is outside its allowed range, has the wrong shape, or is not finite."""


class DegenerateNeighbourhoodError(PartflowError):
    """A particle's neighbourhood cannot support the requested operator.

    Raised when a particle has too few neighbours within the influence radius, or when the
    smoothing-difference moment matrix of the particle is singular or ill-conditioned.
    The attributes identify the particle so the caller can repair the cloud.
    """

    def __init__(self, message: str, *, index: int, position: tuple[float, ...],
                 neighbour_count: int, condition_number: float | None = None) -> None:
        super().__init__(message)
        self.index = index
        self.position = position
        self.neighbour_count = neighbour_count
        self.condition_number = condition_number


class SimulationBlowUpError(PartflowError):
    """A time-dependent run produced a non-finite value or violated a stability limit.

    ``step`` and ``time`` locate the failure; ``checkpoint`` is the path of the last good
    checkpoint written before the failure (``None`` when none was written).
    """

    def __init__(self, message: str, *, step: int, time: float, checkpoint: str | None = None) -> None:
        super().__init__(message)
        self.step = step
        self.time = time
        self.checkpoint = checkpoint
